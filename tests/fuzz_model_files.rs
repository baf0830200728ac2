//! Bounded fuzzing of model files, data files and input CSVs
//! (docs/reliability.md "Model files, data files and input CSVs").
//!
//! Every example model of `models/` and its data files are mutated with a
//! seeded generator (byte flips, deleted, duplicated and swapped lines,
//! numbers replaced by huge, negative, NaN, zero or out-of-range values,
//! values of the wrong type, truncation, duplicated blocks, deep nesting,
//! a data file replaced by a device, a FIFO, a directory or an oversized
//! file), and `gyroflex check` runs on each mutant in a child process with
//! a timeout and a memory cap. The oracle: exit 0 with nothing on stderr,
//! or exit 1 with exactly one stderr line `error: <model file>: …`; never
//! a signal, a panic, a timeout or the memory cap.
//!
//! Environment: `GYROFLEX_FUZZ_CASES` (default 300), `GYROFLEX_FUZZ_SEED`
//! (default 11), `GYROFLEX_FUZZ_CASE` (run that one case only, to
//! reproduce), `GYROFLEX_FUZZ_SECONDS` (time budget, default 60: no new
//! case starts after it). Failing mutants are kept under
//! `$CARGO_TARGET_TMPDIR/fuzz_model_files/`.

use gyroflex::model::limits;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Wall-clock limit of one `gyroflex check`.
const TIMEOUT: Duration = Duration::from_secs(10);
/// Address-space limit of the child (`ulimit -v`, KiB): 1 GiB.
const MEMORY_CAP_KIB: u64 = 1 << 20;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// splitmix64: small, seedable, reproducible.
struct Rng(u64);

impl Rng {
    /// The generator of case `case` of run `seed` (each case reproducible
    /// alone).
    fn for_case(seed: u64, case: usize) -> Rng {
        let mut r = Rng(seed ^ (case as u64).wrapping_mul(0xA076_1D64_78BD_642F));
        r.next();
        r
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Values a number is replaced by: limits and beyond, the floating-point
/// extremes, non-numbers and values of the wrong type.
const NASTY: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e-300",
    "1e300",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "64",
    "65",
    "100",
    "101",
    "200",
    "500",
    "3000",
    "100000",
    "1000000000",
    "1e9",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "[1.0, 2.0]",
    "[[0.0, 0.0, 0.0]]",
];

/// A file of a case: its path relative to the case folder and its bytes.
#[derive(Clone)]
struct File {
    rel: String,
    bytes: Vec<u8>,
}

/// One example model and the data files it references.
#[derive(Clone)]
struct Example {
    model: File,
    data: Vec<File>,
}

fn examples() -> Vec<Example> {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let data_dir = models.join("data");
    let data: Vec<File> = std::fs::read_dir(&data_dir)
        .map(|d| {
            let mut v: Vec<File> = d
                .filter_map(|e| e.ok())
                .map(|e| File {
                    rel: format!("data/{}", e.file_name().to_string_lossy()),
                    bytes: std::fs::read(e.path()).unwrap(),
                })
                .collect();
            v.sort_by(|a, b| a.rel.cmp(&b.rel));
            v
        })
        .unwrap_or_default();
    gyroflex::examples::example_model_files()
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            let text = String::from_utf8_lossy(&bytes).to_string();
            Example {
                model: File {
                    rel: p.file_name().unwrap().to_string_lossy().to_string(),
                    bytes,
                },
                data: data
                    .iter()
                    .filter(|d| text.contains(&d.rel))
                    .cloned()
                    .collect(),
            }
        })
        .collect()
}

/// Byte ranges of the lines of `b` (without their `\n`).
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            v.push((start, i));
            start = i + 1;
        }
    }
    if start < b.len() {
        v.push((start, b.len()));
    }
    v
}

/// Byte ranges of the numbers of `b` (`-1.5e3`, `20`).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b[i] == b'.'
                    || b[i] == b'e'
                    || b[i] == b'E'
                    || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            v.push((s, i));
        } else {
            i += 1;
        }
    }
    v
}

/// Byte ranges of the values after `=` (TOML) or `:` (JSON) up to the end
/// of the line or the next `,`.
fn values(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for (s, e) in lines(b) {
        let line = &b[s..e];
        if let Some(k) = line.iter().position(|&c| c == b'=' || c == b':') {
            let from = s + k + 1;
            let to = line[k + 1..]
                .iter()
                .position(|&c| c == b',')
                .map_or(e, |p| from + p);
            if to > from {
                v.push((from, to));
            }
        }
    }
    v
}

fn splice(b: &mut Vec<u8>, (s, e): (usize, usize), with: &[u8]) {
    b.splice(s..e, with.iter().copied());
}

/// Applies one random text mutation to `b`; returns its description.
fn mutate_text(b: &mut Vec<u8>, rng: &mut Rng) -> String {
    if b.is_empty() {
        b.extend_from_slice(b"x");
        return "empty -> x".into();
    }
    let ls = lines(b);
    match rng.below(12) {
        0 => {
            let i = rng.below(b.len());
            let v = rng.next() as u8;
            b[i] = v;
            format!("byte {i} = {v:#04x}")
        }
        1 => {
            let i = rng.below(b.len());
            b[i] ^= 1 << rng.below(8);
            format!("bit flip at byte {i}")
        }
        2 if !ls.is_empty() => {
            let (s, e) = *rng.pick(&ls);
            let e = (e + 1).min(b.len());
            b.drain(s..e);
            format!("deleted bytes {s}..{e} (a line)")
        }
        3 if !ls.is_empty() => {
            let (s, e) = *rng.pick(&ls);
            let mut line = b[s..e].to_vec();
            line.push(b'\n');
            splice(b, (s, s), &line);
            format!("duplicated the line at byte {s}")
        }
        4 if ls.len() > 1 => {
            let (a, c) = (rng.below(ls.len()), rng.below(ls.len()));
            let (x, y) = (ls[a.min(c)], ls[a.max(c)]);
            if x != y {
                let (lx, ly) = (b[x.0..x.1].to_vec(), b[y.0..y.1].to_vec());
                splice(b, y, &lx);
                splice(b, x, &ly);
            }
            format!("swapped the lines at bytes {} and {}", x.0, y.0)
        }
        5 => {
            let i = rng.below(b.len());
            b.truncate(i);
            format!("truncated to {i} bytes")
        }
        6..=8 => {
            let ns = numbers(b);
            if ns.is_empty() {
                return "no number".into();
            }
            let r = *rng.pick(&ns);
            let with = *rng.pick(NASTY);
            let old = String::from_utf8_lossy(&b[r.0..r.1]).to_string();
            splice(b, r, with.as_bytes());
            format!("number {old} at byte {} -> {with}", r.0)
        }
        9 => {
            let vs = values(b);
            if vs.is_empty() {
                return "no value".into();
            }
            let r = *rng.pick(&vs);
            let with = *rng.pick(&[" \"text\"", " []", " {}", " true", " [[[]]]", " -", ""]);
            splice(b, r, with.as_bytes());
            format!("value at byte {} -> {with:?}", r.0)
        }
        10 if !ls.is_empty() => {
            let a = rng.below(ls.len());
            let n = 1 + rng.below(12);
            let end = (a + n).min(ls.len() - 1);
            let (s, e) = (ls[a].0, (ls[end].1 + 1).min(b.len()));
            let block = b[s..e].to_vec();
            let times = 1 + rng.below(64);
            let mut ins = Vec::new();
            for _ in 0..times {
                ins.extend_from_slice(&block);
                if !block.ends_with(b"\n") {
                    ins.push(b'\n');
                }
            }
            splice(b, (e, e), &ins);
            format!("repeated bytes {s}..{e} {times} more times")
        }
        _ => {
            let vs = values(b);
            if vs.is_empty() {
                return "no value".into();
            }
            let r = *rng.pick(&vs);
            let depth = *rng.pick(&[64usize, 200, 5000, 100_000]);
            let mut with = vec![b' '];
            with.extend(std::iter::repeat_n(b'[', depth));
            with.extend(std::iter::repeat_n(b']', depth));
            splice(b, r, &with);
            format!("value at byte {} -> {depth} nested arrays", r.0)
        }
    }
}

/// What a mutated file becomes on disk.
enum Content {
    Bytes(Vec<u8>),
    /// A symbolic link to this path (a device).
    Link(&'static str),
    Fifo,
    Directory,
    /// Larger than any limit: `n` bytes of spaces after the text.
    Padded(Vec<u8>, usize),
}

/// One case: the example, the file mutated (0: the model, k: data file
/// k − 1), its new content and what was done.
struct Case {
    example: Example,
    target: usize,
    content: Content,
    what: Vec<String>,
}

fn make_case(examples: &[Example], seed: u64, n: usize) -> Case {
    let mut rng = Rng::for_case(seed, n);
    let example = rng.pick(examples).clone();
    let target = if example.data.is_empty() || rng.below(3) > 0 {
        0
    } else {
        1 + rng.below(example.data.len())
    };
    let mut bytes = if target == 0 {
        example.model.bytes.clone()
    } else {
        example.data[target - 1].bytes.clone()
    };
    let mut what = Vec::new();
    let special = rng.below(100);
    let content = match special {
        0 => Content::Link("/dev/zero"),
        1 => Content::Link("/dev/urandom"),
        2 => Content::Fifo,
        3 => Content::Directory,
        4 => {
            let max = if target == 0 {
                limits::MAX_MODEL_FILE_BYTES
            } else {
                limits::MAX_DATA_FILE_BYTES
            };
            Content::Padded(bytes.clone(), max as usize + 1 - bytes.len())
        }
        _ => {
            for _ in 0..1 + rng.below(3) {
                what.push(mutate_text(&mut bytes, &mut rng));
            }
            Content::Bytes(bytes)
        }
    };
    match &content {
        Content::Link(to) => what.push(format!("symlink to {to}")),
        Content::Fifo => what.push("a FIFO".into()),
        Content::Directory => what.push("a directory".into()),
        Content::Padded(_, n) => what.push(format!("padded with {n} spaces")),
        Content::Bytes(_) => {}
    }
    Case {
        example,
        target,
        content,
        what,
    }
}

/// Writes the case's files under `dir`; returns the model's path.
fn write_case(case: &Case, dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("data")).unwrap();
    let files = std::iter::once(&case.example.model).chain(&case.example.data);
    for (k, f) in files.enumerate() {
        let p = dir.join(&f.rel);
        if k != case.target {
            std::fs::write(&p, &f.bytes).unwrap();
            continue;
        }
        match &case.content {
            Content::Bytes(b) => std::fs::write(&p, b).unwrap(),
            Content::Link(to) => std::os::unix::fs::symlink(to, &p).unwrap(),
            Content::Fifo => {
                let st = Command::new("mkfifo").arg(&p).status().unwrap();
                assert!(st.success(), "mkfifo {}", p.display());
            }
            Content::Directory => std::fs::create_dir(&p).unwrap(),
            Content::Padded(b, n) => {
                let mut all = b.clone();
                all.resize(b.len() + n, b' ');
                std::fs::write(&p, all).unwrap();
            }
        }
    }
    dir.join(&case.example.model.rel)
}

/// The outcome of `gyroflex check` on a mutant.
#[derive(Debug)]
enum Outcome {
    Accepted,
    /// The error line.
    Refused(String),
    Failed(String),
}

/// Runs `gyroflex check model` under the timeout and the memory cap and
/// applies the oracle.
fn run_check(model: &Path, dir: &Path) -> Outcome {
    use std::os::unix::process::ExitStatusExt as _;
    let (out_p, err_p) = (dir.join("stdout.txt"), dir.join("stderr.txt"));
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {MEMORY_CAP_KIB} && exec \"$0\" check \"$1\""
        ))
        .arg(env!("CARGO_BIN_EXE_gyroflex"))
        .arg(model)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_p).unwrap())
        .stderr(std::fs::File::create(&err_p).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Outcome::Failed(format!("timeout: still running after {TIMEOUT:?}"));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_p).unwrap()).to_string();
    let stdout_len = std::fs::metadata(&out_p).unwrap().len();
    if let Some(sig) = status.signal() {
        let cap = if stderr.contains("memory allocation") {
            " (the memory cap)"
        } else {
            ""
        };
        return Outcome::Failed(format!("signal {sig}{cap}; stderr: {stderr:?}"));
    }
    if stderr.contains("panicked") {
        return Outcome::Failed(format!("panic; stderr: {stderr:?}"));
    }
    match status.code() {
        Some(0) if stderr.is_empty() && stdout_len > 0 => Outcome::Accepted,
        Some(0) => Outcome::Failed(format!(
            "exit 0 with stderr {stderr:?} and {stdout_len} bytes of stdout"
        )),
        Some(1) => {
            let lines: Vec<&str> = stderr.lines().collect();
            let want = format!("error: {}: ", model.display());
            if lines.len() == 1 && lines[0].starts_with(&want) && stdout_len == 0 {
                Outcome::Refused(lines[0].to_string())
            } else {
                Outcome::Failed(format!(
                    "exit 1 without one line starting {want:?}: {stderr:?}"
                ))
            }
        }
        c => Outcome::Failed(format!("exit status {c:?}; stderr: {stderr:?}")),
    }
}

/// Counts of a run.
#[derive(Default)]
struct Tally {
    run: usize,
    accepted: usize,
    refused: usize,
    /// Refusals by a limit, as not a regular file, at the initial state.
    by_limit: usize,
    not_regular: usize,
    at_initial_state: usize,
    failures: Vec<String>,
}

impl Tally {
    fn refused(&mut self, line: &str) {
        self.refused += 1;
        if line.contains("expected at most") || line.contains("of at most") {
            self.by_limit += 1;
        } else if line.contains("(a regular file)") {
            self.not_regular += 1;
        } else if line.contains("at its initial state") {
            self.at_initial_state += 1;
        }
    }
}

#[test]
fn mutated_model_and_data_files_are_accepted_or_refused_in_one_line() {
    let cases: usize = env_or("GYROFLEX_FUZZ_CASES", 300);
    let seed: u64 = env_or("GYROFLEX_FUZZ_SEED", 11);
    let budget = Duration::from_secs(env_or("GYROFLEX_FUZZ_SECONDS", 60));
    let only: Option<usize> = std::env::var("GYROFLEX_FUZZ_CASE")
        .ok()
        .and_then(|v| v.parse().ok());
    let examples = examples();
    assert!(examples.len() >= 3);
    assert!(
        examples.iter().any(|e| !e.data.is_empty()),
        "no example references a data file"
    );
    let keep = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_model_files");
    let tally = Mutex::new(Tally::default());
    let next = AtomicUsize::new(0);
    let start = Instant::now();
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    let ids: Vec<usize> = match only {
        Some(c) => vec![c],
        None => (0..cases).collect(),
    };
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= ids.len() || start.elapsed() > budget {
                    break;
                }
                let n = ids[k];
                let case = make_case(&examples, seed, n);
                let dir = tempfile::Builder::new()
                    .prefix("inputlimits-fuzz-")
                    .tempdir()
                    .unwrap();
                let model = write_case(&case, dir.path());
                let outcome = run_check(&model, dir.path());
                let mut t = tally.lock().unwrap();
                t.run += 1;
                match outcome {
                    Outcome::Accepted => t.accepted += 1,
                    Outcome::Refused(line) => t.refused(&line),
                    Outcome::Failed(why) => {
                        let target = std::iter::once(&case.example.model)
                            .chain(&case.example.data)
                            .nth(case.target)
                            .unwrap();
                        let kept = keep.join(format!("seed{seed}-case{n}"));
                        let _ = std::fs::remove_dir_all(&kept);
                        let _ = copy_plain(dir.path(), &kept);
                        t.failures.push(format!(
                            "case {n} (GYROFLEX_FUZZ_SEED={seed} GYROFLEX_FUZZ_CASE={n}): {} of {}: {}: {why} [kept in {}]",
                            target.rel,
                            case.example.model.rel,
                            case.what.join("; "),
                            kept.display()
                        ));
                    }
                }
            });
        }
    });
    let t = tally.into_inner().unwrap();
    println!(
        "fuzz_model_files: seed {seed}, {} of {} cases in {:.1} s: {} accepted, {} refused in one line ({} by a limit, {} not a regular file, {} at the initial state), {} failures",
        t.run,
        ids.len(),
        start.elapsed().as_secs_f64(),
        t.accepted,
        t.refused,
        t.by_limit,
        t.not_regular,
        t.at_initial_state,
        t.failures.len()
    );
    for f in &t.failures {
        println!("  {f}");
    }
    assert!(
        t.failures.is_empty(),
        "{} failing cases:\n{}",
        t.failures.len(),
        t.failures.join("\n")
    );
    assert!(t.run > 0);
}

/// Copies the regular files of a case folder (not FIFOs or links).
fn copy_plain(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let ft = e.file_type()?;
        let dest = to.join(e.file_name());
        if ft.is_dir() {
            copy_plain(&e.path(), &dest)?;
        } else if ft.is_file() && e.metadata()?.len() < (1 << 20) {
            std::fs::copy(e.path(), dest)?;
        }
    }
    Ok(())
}

/// The same mutations on the example input CSV, parsed in this process and
/// mapped to the model's inputs: a table or one error line naming the file
/// (a panic fails the test).
#[test]
fn mutated_input_csvs_are_read_or_refused_in_one_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let model = gyroflex::model::Model::from_file(&dir.join("space_robot.toml")).unwrap();
    let table = gyroflex::variables::VariableTable::new(&model);
    let original = std::fs::read(dir.join("space_robot_manoeuvre.csv")).unwrap();
    let cases: usize = env_or("GYROFLEX_FUZZ_CASES", 300) * 10;
    let seed: u64 = env_or("GYROFLEX_FUZZ_SEED", 11);
    let (mut ok, mut refused) = (0, 0);
    for n in 0..cases {
        let mut rng = Rng::for_case(seed ^ 0xC5C5, n);
        let mut b = original.clone();
        let mut what = Vec::new();
        for _ in 0..1 + rng.below(3) {
            what.push(mutate_text(&mut b, &mut rng));
        }
        let text = String::from_utf8_lossy(&b);
        let result = gyroflex::csv::parse_inputs_of(&text, "in.csv")
            .and_then(|t| t.input_vars(&table).map(|_| t));
        match result {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(
                    e.starts_with("in.csv: line ") && !e.contains('\n'),
                    "case {n} (seed {seed}: {}): {e:?}",
                    what.join("; ")
                );
                refused += 1;
            }
        }
    }
    println!("fuzz input CSV: seed {seed}, {cases} cases: {ok} read, {refused} refused");
}
