// scripts/lint-timing.mjs: refuses wall-clock bounds in the test suites (issue 24). A test asserts
// behaviour; how long something takes is a figure of `npm run bench`, never a pass/fail, since a
// slower or busier machine would fail a correct build. scripts/test.mjs runs this before any suite.
//
// What it refuses, statement by statement (a statement: a line, with the lines after it while its
// brackets are open):
//   1. a measured time compared with a constant (`<`, `<=`, `>`, `>=`): a clock read
//      (performance.now(), Date.now(), process.hrtime, Instant::now(), SystemTime::now(), .elapsed())
//      or a variable declared from one (`const elapsed = Date.now() - started`, `let whole =
//      clock.elapsed()...`), against a number literal, a `const` declared as one, or
//      Duration::from_millis(50) and the like; also expect(measured).toBeLessThan(constant) and its
//      kin. A comparison in a `while`/`for` header is a deadline that stops a hung wait: allowed.
//   2. in an assertion (assert..., expect(...)), a value named as a time in milliseconds (`ms`,
//      `total_ms`, `durationMs`, `elapsed`, `millis...`) compared with a non-zero constant: the long-task
//      budget `longTasks.every((ms) => ms <= 100)` was one. A sign check (`>= 0`, `> 0`) is fine.
// Timeouts that stop a hung test ({ timeout: 120_000 }, waitForTimeout, setTimeout, a spawn's
// timeout) are not comparisons and pass. A line (or the line above it) with the comment
// `lint-timing: allow` is skipped: say there why it is not a speed assertion.
//
//   node scripts/lint-timing.mjs      lints the repository's test files, prints file:line: why

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');

const CLOCK = /\bperformance\s*\.\s*now\s*\(|\bDate\s*\.\s*now\s*\(|\bnew\s+Date\s*\(\s*\)\s*\.\s*getTime\s*\(|\bprocess\s*\.\s*hrtime\b|\bInstant\s*::\s*now\s*\(|\bSystemTime\s*::\s*now\s*\(|\.\s*elapsed\s*\(/;
const TIME_NAME = /^(?:ms|millis\w*|elapsed\w*|\w+_ms|\w*[a-z0-9]Ms)$/;
const ASSERTION = /\b(?:assert\w*|debug_assert\w*)\s*!?\s*[.(]|\bexpect\s*\(/;
const ALLOW = /lint-timing:\s*allow/;
const NUMBER = /^-?(?:\d[\d_]*(?:\.[\d_]*)?|\.\d[\d_]*)(?:e[+-]?\d+)?(?:_?(?:f32|f64|u8|u16|u32|u64|u128|usize|i32|i64|i128|isize))?$/i;
const CASTS = new Set(['as', 'f32', 'f64', 'u32', 'u64', 'u128', 'usize', 'i32', 'i64', 'Number']);
const MATCHER = /\bexpect\s*\(([^;]*?)\)\s*\.\s*(?:not\s*\.\s*)?(?:toBeLessThan|toBeLessThanOrEqual|toBeGreaterThan|toBeGreaterThanOrEqual)\s*\(([^()]*)\)/g;
const LOOP_HEADER = /^\s*(?:\}\s*)?(?:while|for)\b/;

/** The text with string and template literals and comments blanked out (same length, same lines). */
function blankLiterals(text, rust) {
  let out = '';
  let k = 0;
  while (k < text.length) {
    const c = text[k];
    const next = text[k + 1];
    if (c === '/' && next === '/') {
      const end = text.indexOf('\n', k);
      const stop = end < 0 ? text.length : end;
      out += text.slice(k, stop).replace(/[^\n]/g, ' ');
      k = stop;
    } else if (c === '/' && next === '*') {
      const end = text.indexOf('*/', k + 2);
      const stop = end < 0 ? text.length : end + 2;
      out += text.slice(k, stop).replace(/[^\n]/g, ' ');
      k = stop;
    } else if (rust && c === 'r' && /^r#*"/.test(text.slice(k, k + 8)) && !/[\w]/.test(text[k - 1] ?? '')) {
      // a raw string r#"..."#
      const hashes = /^r(#*)"/.exec(text.slice(k, k + 8))[1];
      const close = text.indexOf(`"${hashes}`, k + hashes.length + 2);
      const stop = close < 0 ? text.length : close + hashes.length + 1;
      out += text.slice(k, stop).replace(/[^\n]/g, ' ');
      k = stop;
    } else if (!rust && c === '/' && regexCanStart(out.slice(-40))) {
      // a regular expression literal: to its closing slash (outside a [class]), on this line
      let j = k + 1;
      let inClass = false;
      while (j < text.length && text[j] !== '\n') {
        if (text[j] === '\\') j++;
        else if (text[j] === '[') inClass = true;
        else if (text[j] === ']') inClass = false;
        else if (text[j] === '/' && !inClass) break;
        j++;
      }
      out += ' '.repeat(Math.min(j + 1, text.length) - k);
      k = j + 1;
    } else if (c === '"' || c === '`' || (c === "'" && !rust)) {
      // a template literal's ${...} parts stay code: they can compare a measured time too
      let j = k + 1;
      out += ' ';
      while (j < text.length && text[j] !== c && (rust || c === '`' || text[j] !== '\n')) {
        if (text[j] === '\\') {
          out += text[j + 1] === '\n' ? ' \n' : '  ';
          j += 2;
          continue;
        }
        if (c === '`' && text[j] === '$' && text[j + 1] === '{') {
          let depth = 0;
          const start = j;
          while (j < text.length) {
            if (text[j] === '{') depth++;
            else if (text[j] === '}' && --depth === 0) break;
            j++;
          }
          out += text.slice(start, j + 1);
          j++;
          continue;
        }
        out += text[j] === '\n' ? '\n' : ' ';
        j++;
      }
      if (j < text.length && text[j] === c) {
        out += ' ';
        k = j + 1;
      } else k = j; // an unterminated quote (or a lone one): stop at the line's end
    } else if (c === "'" && rust) {
      // a char literal ('{', '\n') or a lifetime ('a): blank a char literal only
      const m = /^'(?:\\.[^']*|[^'\\])'/.exec(text.slice(k, k + 12));
      if (m) {
        out += ' '.repeat(m[0].length);
        k += m[0].length;
      } else {
        out += c;
        k++;
      }
    } else {
      out += c;
      k++;
    }
  }
  return out;
}

/** Whether a `/` after the code so far starts a regular expression (not a division). */
function regexCanStart(before) {
  const m = /(\S+)\s*$/.exec(before);
  if (!m) return true;
  const last = m[1];
  return /[(,=:[!&|?{};+\-*%<>~^]$/.test(last) || /(?:^|[^\w$])(?:return|typeof|case|do|else|in|of|void|yield|await)$/.test(last);
}

/** The ranges of a Rust file's `#[cfg(test)]` items (a module's braces), as [firstLine, lastLine], 0-based. */
function cfgTestRanges(lines) {
  const ranges = [];
  for (let i = 0; i < lines.length; i++) {
    if (!/#\[cfg\(test\)\]/.test(lines[i])) continue;
    let depth = 0;
    let opened = false;
    let j = i;
    for (; j < lines.length; j++) {
      for (const c of lines[j].slice(j === i ? lines[j].indexOf(']') + 1 : 0)) {
        if (c === '{') { depth++; opened = true; } else if (c === '}') depth--;
      }
      if ((opened && depth <= 0) || (!opened && /;\s*$/.test(lines[j]))) break;
    }
    ranges.push([i, Math.min(j, lines.length - 1)]);
    i = j;
  }
  return ranges;
}

/** Statements: a line and the lines after it while brackets stay open (up to 40 lines). */
function statements(lines) {
  const out = [];
  for (let i = 0; i < lines.length; i++) {
    let depth = 0;
    let j = i;
    for (; j < lines.length && j < i + 40; j++) {
      for (const c of lines[j]) {
        if (c === '(' || c === '[') depth++;
        else if (c === ')' || c === ']') depth--;
      }
      if (depth <= 0) break;
    }
    const last = Math.min(j, lines.length - 1);
    out.push({ first: i, last, text: lines.slice(i, last + 1).join('\n') });
    i = last;
  }
  return out;
}

const OPEN = '([{';
const CLOSE = ')]}';

/** The operand of a comparison operator at [at, end): walked back (dir -1) or on (dir 1) to a boundary. */
function operand(text, at, end, dir) {
  let depth = 0;
  let k = dir < 0 ? at - 1 : end;
  const stop = (c, prev, nextChar) =>
    ',;?'.includes(c) || c === '=' || c === '<' || c === '>' || (c === '!' && nextChar === '=') ||
    (c === '&' && (prev === '&' || nextChar === '&')) || (c === '|' && (prev === '|' || nextChar === '|')) ||
    (c === ':' && prev !== ':' && nextChar !== ':');
  while (k >= 0 && k < text.length) {
    const c = text[k];
    if (dir > 0 && c === '{' && depth === 0) break; // `if elapsed > 100.0 {`: the block is not the operand
    if ((dir < 0 ? CLOSE : OPEN).includes(c)) depth++;
    else if ((dir < 0 ? OPEN : CLOSE).includes(c)) {
      if (depth === 0) break;
      depth--;
    } else if (depth === 0 && stop(c, text[k - 1], text[k + 1])) break;
    k += dir;
  }
  const piece = dir < 0 ? text.slice(k + 1, at) : text.slice(end, k);
  // `return x < 5` / `=> x < 5`: the keyword is not part of the operand
  return piece.replace(/^\s*(?:return|await|yield)\b/, '').trim();
}

/** The comparison operators of a statement: [operator index, end index]. */
function comparisons(text) {
  const out = [];
  const re = /<=|>=|<|>/g;
  let m;
  while ((m = re.exec(text))) {
    const before = text[m.index - 1];
    const after = text[m.index + m[0].length];
    // not `=>`, `->`, `<<`, `>>`, `>>=`, `<=>`
    if ('=-<>'.includes(before ?? ' ') || '<>='.includes(after ?? ' ')) continue;
    out.push([m.index, m.index + m[0].length]);
  }
  return out;
}

/** Whether an operand is a constant: number literals, named number constants, Duration::from_*(n), arithmetic. */
function isConstant(piece, constants) {
  const stripped = piece.replace(/\b(?:std\s*::\s*)?(?:time\s*::\s*)?Duration\s*::\s*from_\w+\s*\(\s*([^()]*)\)/g, ' $1 ');
  const tokens = stripped.split(/[\s()*+/-]+/).filter(Boolean);
  if (!tokens.length) return false;
  let numbers = 0;
  for (const token of tokens) {
    if (NUMBER.test(token) || constants.has(token)) numbers++;
    else if (!CASTS.has(token)) return false;
  }
  return numbers > 0;
}

const isZero = (piece) => /^-?0*(?:\.0*)?(?:_?f64|_?f32)?$/.test(piece.replace(/[\s()]/g, '')) && /0/.test(piece);
const identifiers = (piece) => piece.match(/[A-Za-z_$][\w$]*/g) ?? [];

/** Whether an operand holds a measured time: a clock read or a variable declared from one. */
function isMeasured(piece, tainted) {
  return CLOCK.test(piece) || identifiers(piece).some((name) => tainted.has(name));
}

/** Whether an operand is a value named as a time in milliseconds (a name on its path: `r.timings_ms.total`, `ms`). */
function isTimeNamed(piece) {
  return identifiers(piece.replace(/\([^()]*\)/g, '')).some((name) => TIME_NAME.test(name));
}

/**
 * Lints one file's text. `file` names it in the messages and picks the language (.rs: Rust; in
 * solver-wasm/src only #[cfg(test)] items are read). Returns [{ file, line, message }], line 1-based.
 */
export function lintTiming(text, file) {
  const rust = file.endsWith('.rs');
  const raw = text.split('\n');
  const blank = blankLiterals(text, rust).split('\n');
  let inScope = () => true;
  if (rust && /(^|\/)src\//.test(file.replace(/\\/g, '/'))) {
    const ranges = cfgTestRanges(blank);
    inScope = (line) => ranges.some(([a, b]) => line >= a && line <= b);
  }
  const allowed = (line) => ALLOW.test(raw[line] ?? '') || ALLOW.test(raw[line - 1] ?? '');
  const tainted = new Set();
  const constants = new Set();
  const declaration = rust
    ? /\b(?:let\s+(?:mut\s+)?|const\s+|static\s+)([A-Za-z_]\w*)\s*(?::[^=;]*)?=(?!=)([^;]*)/g
    : /\b(?:const|let|var)\s+([A-Za-z_$][\w$]*)\s*(?::[^=;]*)?=(?![=>])([^;]*)/g;
  const problems = [];
  const report = (first, text, index, message) => {
    const line = first + text.slice(0, index).split('\n').length - 1;
    if (!allowed(line) && !problems.some((p) => p.line === line + 1)) problems.push({ file, line: line + 1, message });
  };
  for (const { first, last, text: statement } of statements(blank)) {
    if (!inScope(first) && !inScope(last)) continue;
    for (const m of statement.matchAll(declaration)) {
      const value = m[2].trim();
      if (isMeasured(value, tainted)) tainted.add(m[1]);
      else if (isConstant(value, constants)) constants.add(m[1]);
    }
    const assertion = ASSERTION.test(statement);
    const loopHeader = LOOP_HEADER.test(statement);
    for (const [at, end] of comparisons(statement)) {
      const left = operand(statement, at, end, -1);
      const right = operand(statement, at, end, 1);
      const op = statement.slice(at, end);
      for (const [measured, bound] of [[left, right], [right, left]]) {
        if (!isConstant(bound, constants)) continue;
        if (isMeasured(measured, tainted) && !loopHeader) {
          report(first, statement, at, `a measured time compared with a constant (${measured} ${op} ${bound}): a speed budget belongs in npm run bench, not in a test`);
        } else if (assertion && isTimeNamed(measured) && !isZero(bound)) {
          report(first, statement, at, `an assertion bounds a time (${measured} ${op} ${bound}): a speed budget belongs in npm run bench, not in a test`);
        }
      }
    }
    for (const m of statement.matchAll(MATCHER)) {
      const [, measured, bound] = m;
      if (isConstant(bound, constants) && (isMeasured(measured, tainted) || (isTimeNamed(measured) && !isZero(bound)))) {
        report(first, statement, m.index, `expect() bounds a measured time (${measured.trim()} against ${bound.trim()}): a speed budget belongs in npm run bench, not in a test`);
      }
    }
  }
  return problems.sort((a, b) => a.line - b.line);
}

/** The files the lint reads: tests/**, web/src/**\/*.test.ts, solver-wasm/tests/**\/*.rs, solver-wasm/src/**\/*.rs. */
export function timingLintFiles(root = ROOT) {
  const out = [];
  const walk = (rel, keep) => {
    const dir = path.join(root, rel);
    if (!fs.existsSync(dir)) return;
    for (const entry of fs.readdirSync(dir, { withFileTypes: true })) {
      if (entry.name === 'node_modules' || entry.name.startsWith('.')) continue;
      const child = path.posix.join(rel, entry.name);
      if (entry.isDirectory()) walk(child, keep);
      else if (keep(entry.name)) out.push(child);
    }
  };
  walk('tests', (name) => /\.(?:m|c)?[jt]s$/.test(name));
  walk('web/src', (name) => /\.test\.[jt]s$/.test(name));
  walk('solver-wasm/tests', (name) => name.endsWith('.rs'));
  walk('solver-wasm/src', (name) => name.endsWith('.rs'));
  return out.sort();
}

/** Lints every test file of the repository: { files: how many were read, problems }. */
export function lintRepository(root = ROOT) {
  const files = timingLintFiles(root);
  const problems = files.flatMap((file) => lintTiming(fs.readFileSync(path.join(root, file), 'utf8'), file));
  return { files: files.length, problems };
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const { files, problems } = lintRepository();
  for (const p of problems) console.log(`${p.file}:${p.line}: ${p.message}`);
  console.log(`lint-timing: ${files} files, ${problems.length} wall-clock bound${problems.length === 1 ? '' : 's'}`);
  process.exit(problems.length ? 1 : 0);
}
