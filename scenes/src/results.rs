//! Results a CI understands: one [`SceneOutcome`] per scene run (verdict,
//! every check with its figure, threshold and unit, wall time, outputs or
//! the error), `results.json` for a whole run ([`RunResults`], schema in
//! `schemas/results.schema.json`), the JUnit XML of a run and `report.md`
//! rebuilt from every scene folder in the output root.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::SceneError;
use crate::output::{io_err, write_atomic};
use crate::runner::CheckResult;

/// Version of the `results.json` layout; bumped on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// How a scene run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// It ran and every check passed.
    Pass,
    /// It ran and at least one check failed.
    Fail,
    /// It did not finish (simulation, rendering or I/O error).
    Error,
}

/// One check as `results.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckOutcome {
    /// Check name as in the scene's `[checks]` table (`name[variant]` for
    /// per-variant redundancy checks).
    pub name: String,
    /// Measured figure, in `unit`; `null` when it is not a finite number.
    pub value: Option<f64>,
    /// Threshold, in `unit`.
    pub threshold: Option<f64>,
    /// Unit of value and threshold ([`crate::units`]).
    pub unit: String,
    /// `true` for an upper bound (`max_*`: passes when value ≤ threshold),
    /// `false` for a lower bound (`min_*`).
    pub upper: bool,
    /// Verdict.
    pub pass: bool,
}

impl From<&CheckResult> for CheckOutcome {
    fn from(c: &CheckResult) -> CheckOutcome {
        let finite = |x: f64| x.is_finite().then_some(x);
        CheckOutcome {
            name: c.name.clone(),
            value: finite(c.value),
            threshold: finite(c.threshold),
            unit: c.unit.to_string(),
            upper: !c.name.starts_with("min_"),
            pass: c.pass,
        }
    }
}

/// The outcome of one scene run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneOutcome {
    /// Scene name (also its folder under the output root).
    pub name: String,
    /// The scene file, as selected ([`crate::catalog::display_path`]: a scene of the
    /// embedded catalog is named by its repository file, `scenes/catalog/<name>.toml`).
    pub file: String,
    /// Scene kind: `arm`, `contact`, `chapter7`, `hand` or `redundancy`.
    pub kind: String,
    /// Position in the full (unsharded) work list; orders merged shards.
    pub position: usize,
    /// pass / fail / error.
    pub verdict: Verdict,
    /// Every check (empty for an errored scene).
    pub checks: Vec<CheckOutcome>,
    /// Simulated time \[s\] (`null` for an errored scene).
    pub simulated_s: Option<f64>,
    /// PNG frames written.
    pub frames: usize,
    /// Wall-clock time of the run \[s\].
    pub wall_time_s: f64,
    /// The scene folder relative to the output root (`null` for an error).
    pub out_dir: Option<String>,
    /// Files and folders in the scene folder (frames/ as one entry), sorted.
    pub outputs: Vec<String>,
    /// The error chain, for verdict `error`.
    pub error: Option<String>,
}

impl SceneOutcome {
    /// The outcome of a finished run whose folder is `out_root/<name>/`.
    #[allow(clippy::too_many_arguments)] // the fields of a finished run, all needed
    pub fn finished(
        name: &str,
        file: &Path,
        kind: &str,
        position: usize,
        run: &crate::batch::RunSummary,
        out_root: &Path,
        wall_time_s: f64,
    ) -> SceneOutcome {
        let rel = run.out_dir.strip_prefix(out_root).unwrap_or(&run.out_dir);
        SceneOutcome {
            name: name.into(),
            file: crate::catalog::display_path(file),
            kind: kind.into(),
            position,
            verdict: if run.passed { Verdict::Pass } else { Verdict::Fail },
            checks: run.checks.iter().map(CheckOutcome::from).collect(),
            simulated_s: Some(run.duration),
            frames: run.frames,
            wall_time_s,
            out_dir: Some(rel.display().to_string()),
            outputs: folder_entries(&run.out_dir),
            error: None,
        }
    }

    /// The outcome of a run that failed with `error`.
    pub fn errored(name: &str, file: &Path, kind: &str, position: usize, error: String, wall_time_s: f64) -> SceneOutcome {
        SceneOutcome {
            name: name.into(),
            file: crate::catalog::display_path(file),
            kind: kind.into(),
            position,
            verdict: Verdict::Error,
            checks: Vec::new(),
            simulated_s: None,
            frames: 0,
            wall_time_s,
            out_dir: None,
            outputs: Vec::new(),
            error: Some(error),
        }
    }
}

/// Entries of `dir`, sorted, folders with a trailing `/`.
fn folder_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    if e.path().is_dir() {
                        format!("{name}/")
                    } else {
                        name
                    }
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Which slice of the work list a run covers (`--shard K/N`, K in 1..=N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardId {
    /// K, 1-based.
    pub index: usize,
    /// N.
    pub count: usize,
}

/// Counts of the verdicts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Totals {
    /// Scenes in this file.
    pub scenes: usize,
    /// Verdict pass.
    pub passed: usize,
    /// Verdict fail.
    pub failed: usize,
    /// Verdict error.
    pub errors: usize,
}

/// `results.json`: a whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResults {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// mechlab's version (`CARGO_PKG_VERSION` of the binary).
    pub mechlab_version: String,
    /// Git commit the binary was built from, when known.
    pub git_commit: Option<String>,
    /// Host name, when known.
    pub host: Option<String>,
    /// Start of the run, RFC 3339 UTC (`2026-12-16T18:00:00Z`).
    pub started_at: String,
    /// Wall-clock time of the whole run \[s\].
    pub wall_time_s: f64,
    /// Hash of the selected scene files (all of them, before sharding) and
    /// the mechlab version: shards of one run carry the same fingerprint.
    pub input_fingerprint: String,
    /// Number of scenes in the full (unsharded) work list.
    pub work_list_len: usize,
    /// The shard this run covers; `null` for a full or merged run.
    pub shard: Option<ShardId>,
    /// Verdict counts of `scenes`.
    pub totals: Totals,
    /// One outcome per scene run, in work-list order.
    pub scenes: Vec<SceneOutcome>,
}

impl RunResults {
    /// Counts the verdicts of `scenes`.
    pub fn totals(scenes: &[SceneOutcome]) -> Totals {
        let mut t = Totals { scenes: scenes.len(), ..Totals::default() };
        for s in scenes {
            match s.verdict {
                Verdict::Pass => t.passed += 1,
                Verdict::Fail => t.failed += 1,
                Verdict::Error => t.errors += 1,
            }
        }
        t
    }

    /// Exit status of the run: 0 every check passed, 1 a check failed, 2 a scene errored.
    pub fn exit_code(&self) -> u8 {
        let t = RunResults::totals(&self.scenes);
        if t.errors > 0 {
            2
        } else if t.failed > 0 {
            1
        } else {
            0
        }
    }

    /// Writes `<out>/results.json` (pretty, newline-terminated).
    pub fn write(&self, out: &Path) -> Result<PathBuf, SceneError> {
        std::fs::create_dir_all(out).map_err(io_err(out))?;
        let path = out.join("results.json");
        let json = serde_json::to_string_pretty(self).expect("results serialise");
        write_atomic(&path, format!("{json}\n").as_bytes())?;
        Ok(path)
    }

    /// Reads `<dir>/results.json`.
    pub fn read(dir: &Path) -> Result<RunResults, SceneError> {
        let path = if dir.is_dir() { dir.join("results.json") } else { dir.to_path_buf() };
        let text = crate::error::read_text(&path)?;
        serde_json::from_str(&text).map_err(|e| SceneError::Parse { path, message: e.to_string() })
    }

    /// The JUnit XML of the run: one test suite per scene, one test case
    /// per check (failure message: figure, threshold, unit); an errored
    /// scene is one test case `run` with an error.
    pub fn junit(&self) -> String {
        use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
        let mut report = Report::new("mechlab");
        for s in &self.scenes {
            let mut suite = TestSuite::new(s.name.as_str());
            suite.set_time(std::time::Duration::from_secs_f64(s.wall_time_s.max(0.0)));
            if let Some(e) = &s.error {
                let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
                status.set_message(e.as_str());
                let mut case = TestCase::new("run", status);
                case.set_classname(s.name.as_str());
                suite.add_test_case(case);
            }
            for c in &s.checks {
                let status = if c.pass {
                    TestCaseStatus::success()
                } else {
                    let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
                    st.set_message(check_line(c));
                    st
                };
                let mut case = TestCase::new(c.name.as_str(), status);
                case.set_classname(s.name.as_str());
                suite.add_test_case(case);
            }
            report.add_test_suite(suite);
        }
        report.to_string().expect("JUnit XML serialises")
    }
}

/// `max_tracking_error = 1.2e-3 rad (limit ≤ 1e-3 rad)`.
pub fn check_line(c: &CheckOutcome) -> String {
    let num = |x: Option<f64>| x.map_or("NaN".to_string(), |v| format!("{v:.3e}"));
    let bound = if c.upper { "≤" } else { "≥" };
    format!("{} = {} {} (limit {bound} {} {})", c.name, num(c.value), c.unit, num(c.threshold), c.unit)
}

/// Rebuilds `<out>/report.md` from every scene folder in `out` (each
/// `<out>/<scene>/summary.json`), so successive or sharded runs into one
/// root accumulate: a count line, the errors of this run (from `results`),
/// then one table with one row per scene, whatever its kind — scene, what
/// it runs, verdict, every check (value, unit, limit; ✗ marks a failed one),
/// frames, wall time (from `results` for the scenes it has).
pub fn write_report(out: &Path, results: Option<&RunResults>) -> Result<PathBuf, SceneError> {
    let summaries = scene_summaries(out)?;
    let wall = |name: &str| {
        results
            .and_then(|r| r.scenes.iter().find(|s| s.name == name))
            .map_or("—".to_string(), |s| format!("{:.2}", s.wall_time_s))
    };
    let (mut rows, mut passed) = (String::new(), 0usize);
    for (_, v) in &summaries {
        let name = v["scene"].as_str().unwrap_or_default().to_string();
        let pass = v["passed"].as_bool() == Some(true);
        passed += usize::from(pass);
        let checks: Vec<String> = v["checks"].as_array().into_iter().flatten().map(report_check).collect();
        rows.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} |\n",
            scene_kind(v),
            if pass { "pass" } else { "FAIL" },
            if checks.is_empty() { "—".to_string() } else { checks.join("<br>") },
            v["frames"].as_u64().unwrap_or(0),
            wall(&name),
        ));
    }
    let mut md = String::from("# mechlab run report\n\n");
    md.push_str(&format!("{} scenes in this folder: {passed} pass, {} fail.\n\n", summaries.len(), summaries.len() - passed));
    if let Some(r) = results.filter(|r| r.scenes.iter().any(|s| s.verdict == Verdict::Error)) {
        md.push_str("## Errors\n\n| scene | error |\n|---|---|\n");
        for s in r.scenes.iter().filter(|s| s.verdict == Verdict::Error) {
            let e = s.error.as_deref().unwrap_or_default().replace('|', "\\|").replace('\n', " ");
            md.push_str(&format!("| {} | {e} |\n", s.name));
        }
        md.push('\n');
    }
    md.push_str("| scene | runs | verdict | checks | frames | wall [s] |\n|---|---|---|---|---|---|\n");
    md.push_str(&rows);
    let path = out.join("report.md");
    write_atomic(&path, md.as_bytes())?;
    Ok(path)
}

/// Every scene folder of `out` (a folder with a `summary.json`), sorted by
/// name, with its parsed summary: what the reports are rebuilt from.
pub fn scene_summaries(out: &Path) -> Result<Vec<(PathBuf, Value)>, SceneError> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(out)
        .map_err(io_err(out))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    dirs.sort();
    dirs.into_iter()
        .map(|dir| {
            let path = dir.join("summary.json");
            let text = crate::error::read_text(&path)?;
            let v: Value = serde_json::from_str(&text).map_err(|e| SceneError::Parse { path: path.clone(), message: e.to_string() })?;
            Ok((dir, v))
        })
        .collect()
}

/// The bound a check's threshold is: `≥` for `min_*` checks, else `≤`.
pub fn bound_symbol(check: &str) -> &'static str {
    if check.starts_with("min_") { "≥" } else { "≤" }
}

/// What a scene runs, from its summary: the §9 contact task and law, the §8
/// redundancy resolutions, a joint-space tracking run, or a §7 mechanism.
fn scene_kind(v: &Value) -> String {
    if let Some(c) = v.get("contact") {
        format!("§9 {} task, {}", c["task"].as_str().unwrap_or_default(), c["controller"].as_str().unwrap_or_default())
    } else if let Some(t) = v.get("table") {
        let variants: Vec<&str> = t["rows"].as_array().into_iter().flatten().filter_map(|r| r["variant"].as_str()).collect();
        format!("§8 redundancy: {}", variants.join(", "))
    } else if v["metrics"].get("residual_rms").is_some() {
        "joint-space tracking, model vs physics".into()
    } else {
        "§7 mechanism".into()
    }
}

/// One check of a summary as `✗ name = value unit (≤ limit unit)`.
fn report_check(c: &Value) -> String {
    let name = c["name"].as_str().unwrap_or_default();
    let num = |x: &Value| x.as_f64().map_or("NaN".to_string(), |v| format!("{v:.3e}"));
    let unit = c["unit"].as_str().filter(|u| !u.is_empty() && *u != "1").map_or(String::new(), |u| format!(" {u}"));
    let bound = bound_symbol(name);
    let mark = if c["pass"].as_bool() == Some(true) { "" } else { "✗ " };
    format!("{mark}{name} = {}{unit} ({bound} {}{unit})", num(&c["value"]), num(&c["threshold"]))
}

/// `secs` since the Unix epoch as RFC 3339 UTC, `YYYY-MM-DDTHH:MM:SSZ`
/// (proleptic Gregorian calendar, days-from-civil inverse).
pub fn rfc3339_utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem / 60 % 60, rem % 60)
}

/// FNV-1a 64-bit hash of `bytes` as 16 hex digits (a stable fingerprint,
/// not a cryptographic one).
pub fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_matches_known_instants() {
        assert_eq!(rfc3339_utc(0), "1970-01-01T00:00:00Z");
        // `date -u -d @951782400` = 2000-02-29 00:00:00 (a leap day of a 400-year year).
        assert_eq!(rfc3339_utc(951_782_400), "2000-02-29T00:00:00Z");
        // `date -u -d @1797445009` = 2026-12-16 18:16:49.
        assert_eq!(rfc3339_utc(1_797_445_009), "2026-12-16T18:16:49Z");
    }

    #[test]
    fn fnv1a64_matches_the_reference_vectors() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a64(b"foobar"), "85944171f73967e8");
    }

    #[test]
    fn exit_code_is_error_over_fail_over_pass() {
        let ok = SceneOutcome::errored("a", Path::new("a.toml"), "arm", 0, String::new(), 0.0);
        let mut r = RunResults {
            schema_version: SCHEMA_VERSION,
            mechlab_version: "0".into(),
            git_commit: None,
            host: None,
            started_at: rfc3339_utc(0),
            wall_time_s: 0.0,
            input_fingerprint: String::new(),
            work_list_len: 2,
            shard: None,
            totals: Totals::default(),
            scenes: vec![SceneOutcome { verdict: Verdict::Pass, error: None, ..ok.clone() }],
        };
        assert_eq!(r.exit_code(), 0);
        r.scenes.push(SceneOutcome { verdict: Verdict::Fail, error: None, ..ok.clone() });
        assert_eq!(r.exit_code(), 1);
        r.scenes.push(ok);
        assert_eq!(r.exit_code(), 2);
        let xml = r.junit();
        assert_eq!(xml.matches("<testsuite ").count(), 3, "{xml}");
        assert_eq!(xml.matches("<error").count(), 1, "{xml}");
    }
}
