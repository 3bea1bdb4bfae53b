//! Writes the calibration system of `npm run bench` (issue 18) to disk and times faer on it:
//! `cargo run --release --features bench --example export_system -- DIR [--runs N]`.
//!
//! The system is bench_systems' SP04 correspondence on makehuman_base at closest-point weight 1000
//! (section 1's "SP04 correspondence w_c=1000"). It goes to Matrix Market files for
//! scripts/bench-cholmod.py, which factors it with CHOLMOD:
//! - `DIR/matrix.mtx`: `coordinate real symmetric`, the lower triangle (the CSR matrix's upper
//!   triangle transposed: exactly the entries faer's Cholesky reads);
//! - `DIR/rhs.mtx`: `coordinate real general`, `#n x 3`, every entry (the x, y, z columns).
//!
//! Values are written in Rust's shortest round-trip form, so the files hold the system bit for bit.
//! Prints one JSON line: the system's size and faer's LLT on it (factor and solve of all columns,
//! medians of N runs, default 5).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use garment_solver::bench_systems::{correspondence_system, load, run_direct, BenchOptions};

/// Writes a Matrix Market coordinate file (`kind`: `symmetric` or `general`) through a temporary
/// name, so a reader never sees half a file. `entries` are 0-based `(row, column, value)`.
fn write_matrix_market(path: &Path, kind: &str, rows: usize, cols: usize, entries: &[(usize, usize, f64)]) -> std::io::Result<()> {
    let partial = path.with_extension("mtx.partial");
    let mut out = BufWriter::new(File::create(&partial)?);
    writeln!(out, "%%MatrixMarket matrix coordinate real {kind}")?;
    writeln!(out, "{rows} {cols} {}", entries.len())?;
    for &(i, j, v) in entries {
        writeln!(out, "{} {} {v:e}", i + 1, j + 1)?;
    }
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&partial, path)
}

fn fail(message: String) -> ! {
    eprintln!("export_system: {message}");
    std::process::exit(1);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut options = BenchOptions::default();
    let mut dir = None;
    let mut k = 0;
    while k < args.len() {
        if args[k] == "--runs" {
            options.runs = args.get(k + 1).and_then(|n| n.parse().ok()).filter(|&n| n > 0).unwrap_or_else(|| fail("--runs needs a positive whole number".into()));
            k += 2;
        } else {
            dir = Some(PathBuf::from(&args[k]));
            k += 1;
        }
    }
    let dir = dir.unwrap_or_else(|| fail("usage: export_system DIR [--runs N]".into()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| fail(format!("cannot create {}: {e}", dir.display())));

    let body_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../public/assets/human/makehuman_base.obj");
    let bytes = std::fs::read(body_path).unwrap_or_else(|e| fail(format!("cannot read {body_path}: {e}")));
    let body = load(&bytes, "makehuman_base").unwrap_or_else(|e| fail(format!("{body_path}: {e}")));
    let system = correspondence_system(&body, 1000.0).unwrap_or_else(|e| fail(format!("the correspondence system: {e}")));
    let (a, n) = (&system.matrix, system.matrix.nrows());

    // CSR row i's entries right of the diagonal are the lower triangle's column i
    let mut lower = Vec::with_capacity(a.nnz() / 2 + n);
    for (i, row) in a.row_iter().enumerate() {
        for (&j, &v) in row.col_indices().iter().zip(row.values()) {
            if j >= i {
                lower.push((j, i, v));
            }
        }
    }
    let rhs: Vec<(usize, usize, f64)> = system.rhs.iter().enumerate().flat_map(|(c, column)| column.iter().enumerate().map(move |(i, &v)| (i, c, v))).collect();
    let (matrix_path, rhs_path) = (dir.join("matrix.mtx"), dir.join("rhs.mtx"));
    write_matrix_market(&matrix_path, "symmetric", n, n, &lower).unwrap_or_else(|e| fail(format!("cannot write {}: {e}", matrix_path.display())));
    write_matrix_market(&rhs_path, "general", n, system.rhs.len(), &rhs).unwrap_or_else(|e| fail(format!("cannot write {}: {e}", rhs_path.display())));

    let start = Instant::now();
    let now_ms = || start.elapsed().as_secs_f64() * 1e3;
    let faer = run_direct(&system, &options, &now_ms).unwrap_or_else(|e| fail(format!("faer's LLT: {e}")));
    let report = serde_json::json!({
        "system": system.name,
        "unknowns": n,
        "nnz": a.nnz(),
        "columns": system.rhs.len(),
        "matrix": matrix_path,
        "rhs": rhs_path,
        "faer": faer,
    });
    println!("{report}");
}
