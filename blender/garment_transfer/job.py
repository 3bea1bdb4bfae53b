# The parts of the add-on that need no Blender: the marker naming rule, the axis conversion, the
# job file (SPEC section 2), the command line and the summary of its report (SPEC section 4).
# Kept apart from bpy so that they read (and can be checked) as plain Python.

import json
import os
import shutil
import subprocess

MARKER_PREFIX = "GT_marker"
SIDES = ("source", "target")


class TransferError(Exception):
    """Bad input or a failed run, with a message meant for the user as it is."""


def marker_name(side, name):
    """The object name of one end of a marker pair: GT_marker.source.<name> / GT_marker.target.<name>."""
    return f"{MARKER_PREFIX}.{side}.{name}"


def parse_marker_name(object_name):
    """(side, name) for an object named by the marker rule, else None.

    Blender's duplicate suffix (".001") is part of the name: a copied empty is a new marker that has
    no pair until it is renamed, which the pairing reports.
    """
    parts = object_name.split(".", 2)
    if len(parts) != 3 or parts[0] != MARKER_PREFIX or parts[1] not in SIDES or not parts[2]:
        return None
    return parts[1], parts[2]


def pair_markers(named_points):
    """Pairs of (name, source_point, target_point), sorted by name, from [(object_name, point), ...].

    Objects that do not follow the rule are ignored.
    # Errors
    TransferError naming every marker that has no pair, or a name given twice on one side.
    """
    sides = {"source": {}, "target": {}}
    for object_name, point in named_points:
        parsed = parse_marker_name(object_name)
        if parsed is None:
            continue
        side, name = parsed
        sides[side][name] = point
    unpaired = [marker_name("source", n) for n in sides["source"] if n not in sides["target"]]
    unpaired += [marker_name("target", n) for n in sides["target"] if n not in sides["source"]]
    if unpaired:
        raise TransferError(
            "marker without its pair: " + ", ".join(sorted(unpaired))
            + f" (each {marker_name('source', '<name>')} needs a {marker_name('target', '<name>')})"
        )
    return [(n, sides["source"][n], sides["target"][n]) for n in sorted(sides["source"])]


def blender_to_gltf(point):
    """A point in Blender's Z-up axes in the glTF Y-up axes the exporter writes: (x, y, z) -> (x, z, -y)."""
    x, y, z = point
    return (x, z, -y)


def build_job(source_file, garment_files, target_file, marker_pairs, job_dir):
    """The job (SPEC section 2) as a dict: files relative to job_dir, marker points as given (glTF axes)."""
    rel = lambda f: os.path.relpath(f, job_dir).replace(os.sep, "/")
    return {
        "version": 1,
        "source_body": {"uri": rel(source_file)},
        "garments": [{"uri": rel(f)} for f in garment_files],
        "target_body": {"uri": rel(target_file)},
        "markers": [
            {"name": name, "source": [round(c, 6) for c in src], "target": [round(c, 6) for c in dst]}
            for name, src, dst in marker_pairs
        ],
    }


def write_job(job, path):
    with open(path, "w", encoding="utf-8") as f:
        json.dump(job, f, indent=1)
        f.write("\n")


def resolve_command(node_path, cli_path):
    """[node, cli.mjs] from the add-on's preferences.

    node_path: a path or a command name looked up on PATH ("node" by default). cli_path: the
    command line's bin/garment-transfer.mjs; empty means the `garment-transfer` of an installed
    package on PATH, or GARMENT_TRANSFER_CLI.
    # Errors
    TransferError when node or the command line cannot be found, saying which preference to set.
    """
    node = shutil.which(node_path or "node") or (node_path if node_path and os.path.isfile(node_path) else None)
    if not node:
        raise TransferError(
            f"node not found ({node_path or 'node'!r}): install Node 20 or set the path to node in the add-on's preferences"
        )
    cli = cli_path or os.environ.get("GARMENT_TRANSFER_CLI", "")
    if not cli:
        on_path = shutil.which("garment-transfer")
        cli = os.path.realpath(on_path) if on_path else ""
    if not cli:
        raise TransferError(
            "the garment-transfer command line was not found: set the path to bin/garment-transfer.mjs in the add-on's preferences"
        )
    if not os.path.isfile(cli):
        raise TransferError(f"the garment-transfer command line {cli!r} does not exist: fix the path in the add-on's preferences")
    return [node, cli]


def transfer_args(command, job_path, out_path, report_path):
    return [*command, "transfer", job_path, "--out", out_path, "--report", report_path]


def cli_failure(returncode, stderr):
    """The message for a failed run: the command line's own error lines, as they are."""
    lines = [ln for ln in (stderr or "").splitlines() if ln.strip()]
    # Progress lines start with "[12.3 s]"; the error is what is not progress (usually the last line).
    errors = [ln for ln in lines if not ln.startswith("[")] or lines[-1:]
    kind = {1: "bad input", 2: "usage", 3: "solver failure"}.get(returncode, f"exit status {returncode}")
    return f"garment-transfer failed ({kind}): " + (" | ".join(errors[-3:]) if errors else "no message")


def run_transfer(args, timeout_s=3600):
    """Run the command line to the end; returns its standard error (the progress lines).

    # Errors
    TransferError with the command line's error text when it exits non-zero.
    """
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=timeout_s)
    except FileNotFoundError as e:
        raise TransferError(f"could not run {args[0]!r}: {e}") from e
    except subprocess.TimeoutExpired as e:
        raise TransferError(f"garment-transfer did not finish in {timeout_s} s") from e
    if done.returncode != 0:
        raise TransferError(cli_failure(done.returncode, done.stderr))
    return done.stderr


def report_summary(report):
    """The report's key figures as short lines for the panel."""
    lines = []
    total = report.get("timings_ms", {}).get("total")
    if total is not None:
        lines.append(f"time {total / 1000:.1f} s")
    corr = report.get("correspondence") or {}
    if corr:
        lines.append(
            "body fit: distance mean {:.2e} D, p95 {:.2e} D, flipped under garments {:.1%}".format(
                corr.get("distance_mean", float("nan")), corr.get("distance_p95", float("nan")), corr.get("flipped_under_garments", 0.0)
            )
        )
    for i, m in enumerate(report.get("metrics") or []):
        if not isinstance(m, dict):
            continue
        name = m.get("garment", f"garment {i}")
        parts = []
        if "penetration_rate" in m:
            parts.append(f"penetration {m['penetration_rate']:.2%}")
        if "clearance_error" in m:
            parts.append(f"clearance error {m['clearance_error']:.2e} D")
        if "garment_turned" in m:
            parts.append(f"turned {m['garment_turned']:.2%}")
        if parts:
            lines.append(f"{name}: " + ", ".join(parts))
    return lines
