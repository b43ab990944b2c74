//! The figure book's HTML index and the run report's pages in a real
//! browser (headless Chromium from Debian's `chromium` package): every image
//! loads, the console shows no error, and a screenshot of each index is not
//! blank. `.ci/run` installs
//! Chromium and sets `MECHLAB_BROWSER_TEST=1`, which makes a missing browser
//! a failure; elsewhere the test says it was skipped.

use std::path::Path;
use std::process::Command;

fn chromium() -> Option<&'static str> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"].into_iter().find(|p| Path::new(p).exists())
}

fn headless(args: &[&str], page: &Path) -> std::process::Output {
    let profile = tempfile::tempdir().unwrap();
    Command::new(chromium().unwrap())
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap()
}

/// Whether the browser test can run here (a missing Chromium is a failure
/// under `MECHLAB_BROWSER_TEST`, a skip elsewhere).
fn have_browser() -> bool {
    if chromium().is_none() {
        assert!(std::env::var_os("MECHLAB_BROWSER_TEST").is_none(), "MECHLAB_BROWSER_TEST is set but Chromium is not installed");
        eprintln!("skipped: no Chromium (apt-get install -y chromium)");
        return false;
    }
    true
}

/// Loads `page`: the title its image check sets says every image loaded,
/// and the console shows no error.
fn loads_every_image(page: &Path) {
    let dom = headless(&["--dump-dom"], page);
    let html = String::from_utf8_lossy(&dom.stdout);
    let log = String::from_utf8_lossy(&dom.stderr);
    assert!(html.contains("<title>all images loaded ("), "{}: images missing or page not loaded: {}", page.display(), html.lines().find(|l| l.contains("<title>")).unwrap_or("(no title)"));
    let console_errors: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE") && (l.contains("ERROR") || l.contains("Uncaught"))).collect();
    assert!(console_errors.is_empty(), "{}: console errors: {console_errors:?}", page.display());
}

/// A screenshot of `page` into `shot`: rendered and not blank.
fn screenshot_is_not_blank(page: &Path, shot: &Path) {
    let s = headless(&[&format!("--screenshot={}", shot.display()), "--window-size=1280,1600", "--hide-scrollbars"], page);
    assert!(shot.is_file(), "no screenshot: {}", String::from_utf8_lossy(&s.stderr));
    let img = renders::image::open(shot).unwrap().to_rgba8();
    let inked = img.pixels().filter(|p| p.0[0] < 200 || p.0[1] < 200 || p.0[2] < 200).count();
    assert!(inked > 20_000, "{}: screenshot nearly blank ({inked} dark pixels)", page.display());
}

#[test]
fn figure_book_index_loads_every_image_without_console_errors() {
    if !have_browser() {
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let book = out.path().join("book");
    let o = Command::new(env!("CARGO_BIN_EXE_mechlab")).args(["figures", "--chapter", "2", "--out"]).arg(&book).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = book.join("index.html");
    loads_every_image(&index);
    screenshot_is_not_blank(&index, &out.path().join("index.png"));
}

/// The run report of a contact scene with frames and a redundancy scene
/// (variant filmstrips): the index and every scene page load every image
/// (frames, plots as SVG, strips) without console errors.
#[test]
fn run_report_pages_load_every_image_without_console_errors() {
    if !have_browser() {
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mechlab")).args(["run", "rr_press_wall", "planar_rrr_redundancy", "--quiet", "--out"]).arg(out.path()).env_remove("MECHLAB_CATALOG").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let index = out.path().join("index.html");
    loads_every_image(&index);
    for scene in ["rr_press_wall", "planar_rrr_redundancy"] {
        loads_every_image(&out.path().join(scene).join("index.html"));
    }
    screenshot_is_not_blank(&index, &out.path().join("shot.png"));
}
