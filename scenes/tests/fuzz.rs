//! Fuzz harness (issue 15 item 7): a structured mutator over every catalog
//! scene, run in-process through the library, deterministic from a seed.
//!
//! Each mutant is a catalog scene shortened to a few hundred steps, then
//! given 1–3 TOML-aware edits (delete a key; set a number to 0, −1, ±1e308,
//! NaN, ±∞, 1e-12, 1e9, a huge integer; swap a value's type; empty or grow an
//! array; replace a string by "", "..", "/tmp/x", a 10 kB string, …) or a
//! byte-level corruption (flip, insert 0xFF, truncate, duplicate a line). It
//! is loaded and, when valid, run without frames into a fresh `--out`. A
//! panic, a run past the time budget, or any file written outside `--out`
//! is a finding; bad input and divergence must be clean errors.
//!
//! Quick run (part of `cargo test --release --workspace`): 300 mutants.
//! Long run: `FUZZ_MUTANTS=10000 FUZZ_SEED=1 cargo test --release -p scenes --test fuzz -- --ignored --nocapture`.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use scenes::catalog::AnyScene;
use scenes::runner::FrameRenderer;
use toml::Value;

/// splitmix64: a tiny deterministic PRNG (no dependency, same stream everywhere).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Steps any mutant may run (global cap set before loading).
const STEP_CAP: u64 = 3000;

/// The catalog scenes, each shortened so a valid mutant runs a few hundred
/// to a few thousand steps.
fn bases() -> Vec<(PathBuf, Value)> {
    let dir = scenes::catalog::default_dir();
    let mut out = Vec::new();
    for path in scenes::catalog::scene_files(&dir).unwrap() {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut v: Value = text.parse::<toml::Table>().map(Value::Table).unwrap();
        shorten(&mut v);
        out.push((path, v));
    }
    out
}

fn shorten(v: &mut Value) {
    if let Value::Table(t) = v {
        for (k, x) in t.iter_mut() {
            match (k.as_str(), &x) {
                ("duration", Value::Float(_)) => *x = Value::Float(0.06),
                ("move_time", Value::Float(_)) => *x = Value::Float(0.05),
                // The gripper's hold is the rest of the 0.06 s run.
                ("close_time" | "squeeze_time" | "lift_time", Value::Float(_)) => *x = Value::Float(0.015),
                _ => shorten(x),
            }
        }
    }
}

/// Dotted paths of every value in the tree (tables, arrays and leaves).
fn paths(v: &Value, prefix: &mut Vec<Key>, out: &mut Vec<Vec<Key>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(Key::Name(k.clone()));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push(Key::Index(i));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum Key {
    Name(String),
    Index(usize),
}

fn get_mut<'a>(v: &'a mut Value, path: &[Key]) -> Option<&'a mut Value> {
    let mut cur = v;
    for k in path {
        cur = match (k, cur) {
            (Key::Name(n), Value::Table(t)) => t.get_mut(n)?,
            (Key::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

const NUMBERS: [f64; 12] = [0.0, -1.0, 1.0, 1e308, -1e308, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-12, 1e9, 1e-300, 0.5];

fn mutate_value(rng: &mut Rng, x: &mut Value) {
    let choice = rng.below(10);
    *x = match (&*x, choice) {
        (Value::Float(_) | Value::Integer(_), 0..=6) => Value::Float(NUMBERS[rng.below(NUMBERS.len())]),
        (Value::Float(f), 7) => Value::Float(f * 1e6),
        (Value::Integer(_), 7) => Value::Integer([0, -1, i64::MAX, i64::MIN, 1 << 40][rng.below(5)]),
        (Value::String(_), 0..=6) => {
            let long = "x".repeat(10_000);
            let pick = ["", ".", "..", "/tmp/mechlab-fuzz-escape", "a/../../b", "-rf", "ünï\u{1}cøde", "planar_rr", "force", "press"];
            if choice == 6 {
                Value::String(long)
            } else {
                Value::String(pick[rng.below(pick.len())].to_string())
            }
        }
        (Value::Array(a), 0..=2) => Value::Array(a[..a.len() / 2].to_vec()),
        (Value::Array(a), 3..=5) => {
            let mut b = a.clone();
            if let Some(first) = a.first() {
                b.push(first.clone());
            }
            Value::Array(b)
        }
        (Value::Boolean(b), _) => Value::Boolean(!b),
        (_, 8) => Value::String("oops".into()),
        (_, 9) => Value::Array(vec![]),
        (_, _) => Value::Boolean(true),
    };
}

/// A mutant of `base` as scene text.
fn mutant(rng: &mut Rng, base: &Value) -> String {
    let mut v = base.clone();
    for _ in 0..1 + rng.below(3) {
        let mut all = Vec::new();
        paths(&v, &mut Vec::new(), &mut all);
        let path = all[rng.below(all.len())].clone();
        if rng.below(6) == 0 {
            // delete the key / element
            let (last, parent) = path.split_last().unwrap();
            match (get_mut(&mut v, parent), last) {
                (Some(Value::Table(t)), Key::Name(n)) => {
                    t.remove(n);
                }
                (Some(Value::Array(a)), Key::Index(i)) if *i < a.len() => {
                    a.remove(*i);
                }
                _ => {}
            }
        } else if let Some(x) = get_mut(&mut v, &path) {
            mutate_value(rng, x);
        }
    }
    let text = toml::to_string(&v).unwrap_or_default();
    if rng.below(5) != 0 {
        return text;
    }
    // Byte-level corruption.
    let mut bytes = text.into_bytes();
    if bytes.is_empty() {
        return String::new();
    }
    let at = rng.below(bytes.len());
    match rng.below(4) {
        0 => bytes[at] ^= 1 << rng.below(8),
        1 => bytes.insert(at, 0xFF),
        2 => bytes.truncate(at),
        _ => {
            let line: Vec<u8> = bytes[at..].iter().take_while(|b| **b != b'\n').copied().collect();
            bytes.splice(at..at, line.into_iter().chain([b'\n']));
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

#[derive(Debug, Default)]
struct Tally {
    mutants: usize,
    refused: usize,
    ran: usize,
    run_errors: usize,
    panics: Vec<String>,
    timeouts: Vec<String>,
    escapes: Vec<String>,
}

/// Loads and runs one mutant on a worker thread with a time budget.
fn try_mutant(text: String, path: PathBuf, work: &Path, budget: Duration, tally: &mut Tally, label: &str) {
    let out = work.join("out");
    let (tx, rx) = mpsc::channel();
    let out2 = out.clone();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(move || match AnyScene::parse(&text, &path) {
            Err(_) => None,
            Ok(s) => Some(s.run(&out2, false, &mut FrameRenderer::default()).is_ok()),
        });
        let _ = tx.send(r.map_err(|p| p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default()));
    });
    match rx.recv_timeout(budget) {
        Err(_) => tally.timeouts.push(label.into()),
        Ok(Err(msg)) => tally.panics.push(format!("{label}: {msg}")),
        Ok(Ok(None)) => tally.refused += 1,
        Ok(Ok(Some(ok))) => {
            tally.ran += 1;
            if !ok {
                tally.run_errors += 1;
            }
        }
    }
    // Nothing but `out` may appear in the work folder.
    for e in std::fs::read_dir(work).unwrap() {
        let name = e.unwrap().file_name();
        if name != "out" {
            tally.escapes.push(format!("{label}: wrote {name:?} beside --out"));
        }
    }
    if Path::new("/tmp/mechlab-fuzz-escape").exists() {
        tally.escapes.push(format!("{label}: wrote /tmp/mechlab-fuzz-escape"));
        let _ = std::fs::remove_dir_all("/tmp/mechlab-fuzz-escape");
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn fuzz(seed: u64, count: usize, budget: Duration) -> Tally {
    scenes::error::set_step_cap(STEP_CAP);
    std::panic::set_hook(Box::new(|_| {})); // panics are tallied, not printed
    let bases = bases();
    let catalog_before: Vec<_> = scenes::catalog::scene_files(&scenes::catalog::default_dir()).unwrap();
    let work = tempfile::tempdir().unwrap();
    let mut rng = Rng(seed);
    let mut tally = Tally::default();
    for k in 0..count {
        let (path, base) = &bases[k % bases.len()];
        let text = mutant(&mut rng, base);
        let label = format!("seed {seed} mutant {k} of {}", path.file_name().unwrap().to_string_lossy());
        try_mutant(text, path.clone(), work.path(), budget, &mut tally, &label);
        tally.mutants += 1;
    }
    let _ = std::panic::take_hook();
    assert_eq!(scenes::catalog::scene_files(&scenes::catalog::default_dir()).unwrap(), catalog_before, "the catalog folder changed");
    tally
}

fn report(t: &Tally, seed: u64, secs: f64) {
    eprintln!(
        "fuzz seed {seed}: {} mutants in {secs:.1} s: {} refused at load, {} ran ({} stopped with an error), {} panics, {} timeouts, {} writes outside --out",
        t.mutants,
        t.refused,
        t.ran,
        t.run_errors,
        t.panics.len(),
        t.timeouts.len(),
        t.escapes.len()
    );
    for p in t.panics.iter().chain(&t.timeouts).chain(&t.escapes) {
        eprintln!("  {p}");
    }
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
fn quick_fuzz_of_the_catalog_finds_no_panic_timeout_or_escape() {
    let seed = env_or("FUZZ_SEED", 15u64);
    let t0 = Instant::now();
    let t = fuzz(seed, 300, Duration::from_secs(20));
    report(&t, seed, t0.elapsed().as_secs_f64());
    assert!(t.ran > 20, "too few mutants reached the run stage: {t:?}");
    assert!(t.panics.is_empty() && t.timeouts.is_empty() && t.escapes.is_empty(), "{t:#?}");
}

#[test]
#[ignore = "long run (≥ 10,000 mutants, minutes): FUZZ_MUTANTS=10000 FUZZ_SEED=1 cargo test --release -p scenes --test fuzz -- --ignored --nocapture"]
fn long_fuzz_of_the_catalog() {
    let seed = env_or("FUZZ_SEED", 1u64);
    let count = env_or("FUZZ_MUTANTS", 10_000usize);
    let t0 = Instant::now();
    let t = fuzz(seed, count, Duration::from_secs(30));
    report(&t, seed, t0.elapsed().as_secs_f64());
    assert!(t.panics.is_empty() && t.timeouts.is_empty() && t.escapes.is_empty(), "{t:#?}");
}

/// Every shortened catalog scene is itself valid, so the mutants start from
/// runnable scenes (the run stage is exercised, not only the parser).
#[test]
fn shortened_catalog_scenes_load() {
    scenes::error::set_step_cap(STEP_CAP);
    for (path, v) in bases() {
        let text = toml::to_string(&v).unwrap();
        if let Err(e) = AnyScene::parse(&text, &path) {
            panic!("{}: {e}", path.display());
        }
    }
}
