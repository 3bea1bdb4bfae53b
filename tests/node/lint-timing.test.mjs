// The timing lint of scripts/test.mjs (scripts/lint-timing.mjs, issue 24): it refuses a measured time
// compared with a constant in a test file, naming the line, and lets hang-timeouts and prints pass.
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import { lintRepository, lintTiming, timingLintFiles } from '../../scripts/lint-timing.mjs';

const lines = (text, file = 'tests/e2e/sample.test.mjs') => lintTiming(text, file).map((p) => p.line);

describe('the timing lint refuses', () => {
  const bad = {
    'a Date.now() difference in assert.ok': [
      `const started = Date.now();
await run();
const elapsed = Date.now() - started;
assert.ok(elapsed < 5000, \`took \${elapsed} ms\`);`,
      [4],
    ],
    'performance.now() inline, constant on the left': [`assert.ok(100 >= performance.now() - t0);`, [1]],
    'a named constant as the budget': [
      `const BUDGET_MS = 2 * 1_000;
const t0 = performance.now();
work();
if (performance.now() - t0 > BUDGET_MS) throw new Error('slow');`,
      [4],
    ],
    'expect(...).toBeLessThan': [`const t0 = performance.now();\nexpect(performance.now() - t0).toBeLessThan(50);`, [2]],
    'expect on a time-named field': [`expect(report.timings_ms.total).toBeLessThanOrEqual(3000);`, [1]],
    'a long-task budget (the one issue 24 met)': [
      `const longTasks = await page.evaluate(() => window.__longTasks);
assert.ok(longTasks.every((ms) => ms <= 100), \`main-thread tasks over 100 ms: \${longTasks.join(', ')} ms\`);`,
      [2],
    ],
    'a statement over several lines (the line of the comparison is named)': [
      `const started = Date.now();
assert.ok(
  Date.now() - started
    < 10_000,
  'slow',
);`,
      [4],
    ],
    'a bound after a regular expression and strings with quotes in them': [
      `assert.match(text, /after 'starting'; it "was"/);
const s = "it's";
const started = Date.now();
assert.ok(Date.now() - started < 60_000);`,
      [4],
    ],
  };
  for (const [name, [text, expected]] of Object.entries(bad)) {
    test(name, () => assert.deepEqual(lines(text), expected));
  }

  test('Rust: Instant::now() and .elapsed() against a literal or a Duration', () => {
    const text = `#[test]
fn fast() {
    let clock = std::time::Instant::now();
    run();
    let whole = clock.elapsed().as_secs_f64() * 1e3;
    println!("{whole:.2} ms");
    assert!(whole < 50.0, "a loop took {whole} ms");
    assert!(clock.elapsed() < Duration::from_millis(200));
    assert!(
        clock.elapsed().as_millis()
            <= 20u128
    );
    if whole > 100.0 {
        panic!("slow");
    }
}`;
    assert.deepEqual(lines(text, 'solver-wasm/tests/sample.rs'), [7, 8, 11, 13]);
  });

  test("Rust: in solver-wasm/src, the #[cfg(test)] module only", () => {
    const text = `pub fn budget(now_ms: &dyn Fn() -> f64, started: f64) -> bool {
    let elapsed = std::time::Instant::now();
    elapsed.elapsed().as_secs_f64() < 10.0
}

#[cfg(test)]
mod tests {
    #[test]
    fn quick() {
        let c = '{';
        let clock = std::time::Instant::now();
        assert!(clock.elapsed().as_secs_f64() < 1.0);
    }
}
`;
    assert.deepEqual(lines(text, 'solver-wasm/src/sample.rs'), [12]);
  });

  test('each problem names the file and says why', () => {
    const [problem] = lintTiming('assert.ok(performance.now() - t0 < 50);', 'tests/node/x.test.mjs');
    assert.equal(problem.file, 'tests/node/x.test.mjs');
    assert.equal(problem.line, 1);
    assert.match(problem.message, /measured time compared with a constant .* npm run bench/);
  });
});

describe('the timing lint lets pass', () => {
  const good = {
    'timeouts that stop a hung test': `describe('suite', { timeout: 300_000 }, () => {});
await page.waitForFunction(() => document.body.dataset.transfer !== 'running', null, { timeout: 120_000 });
await page.waitForTimeout(200);
await new Promise((done) => setTimeout(done, 500));
const CLI_TIMEOUT_MS = 5 * 60 * 1000;
spawnSync(process.execPath, ['cli'], { timeout: CLI_TIMEOUT_MS });`,
    'a deadline in a wait loop (the harness waiting for the dev server)': `const deadline = Date.now() + timeoutMs;
while (Date.now() < deadline) {
  await sleep(250);
}
const started = Date.now();
while (Date.now() - started < 30_000 && !ready()) await sleep(100);
for (let t = performance.now(); performance.now() - t < 1000;) poll();`,
    'times printed, not compared': `const started = Date.now();
console.log(\`transfer took \${Date.now() - started} ms\`);
t.diagnostic(\`\${(performance.now() - started).toFixed(0)} ms\`);`,
    'sign checks and figures that are not times': `assert.ok(result.ms >= 0 && Number.isFinite(result.final_change));
assert.ok(r.timings_ms.texture > 0);
assert.ok(longTasks.length < 50 || report.edges > 3);
assert.ok(pings.handled >= 3, \`handled \${pings.handled}\`);`,
    'two clock reads compared with each other (monotonic)': `const before = Date.now();
const after = Date.now();
assert.ok(after >= before);`,
    'comparisons inside strings, regular expressions and comments': `assert.equal(text, 'elapsed < 50 ms');
assert.match(text, /Date.now\\(\\) - t < 5/);
// assert.ok(Date.now() - started < 100);
/* expect(performance.now()).toBeLessThan(5) */`,
    'arrows and generics': `const fast = list.filter((ms) => ms > 3);
const n = a >> 2;`,
    'a line marked lint-timing: allow': `const started = Date.now();
// lint-timing: allow (a retry loop's own give-up, not a speed assertion)
if (Date.now() - started > 60_000) break;`,
  };
  for (const [name, text] of Object.entries(good)) {
    test(name, () => assert.deepEqual(lintTiming(text, 'tests/e2e/sample.test.mjs'), []));
  }

  test('Rust: tolerances, generics, and times printed', () => {
    const text = `#[test]
fn loops() {
    let v: Vec<f64> = lengths();
    assert!(v.len() > 3);
    assert!((clip.duration - 1.0).abs() < 1e-6);
    let clock = Instant::now();
    println!("took {:.1} ms", clock.elapsed().as_secs_f64() * 1e3);
    let pattern = r#"a "quoted" < 5"#;
    assert!(fresh.length() > 5.0 && fresh.length() < 12.0, "waist {}", fresh.length());
}`;
    assert.deepEqual(lintTiming(text, 'solver-wasm/tests/sample.rs'), []);
  });
});

test("the repository's test files have no wall-clock bound", () => {
  const files = timingLintFiles();
  for (const dir of ['tests/node/', 'tests/e2e/', 'web/src/', 'solver-wasm/tests/', 'solver-wasm/src/']) {
    assert.ok(files.some((file) => file.startsWith(dir)), `no file read under ${dir}`);
  }
  const { problems } = lintRepository();
  assert.deepEqual(problems.map((p) => `${p.file}:${p.line}: ${p.message}`), []);
});
