//! The report in a real browser (issue 13): the main job's pages open in headless Chromium
//! from the file system, the player draws its first frame without a script error (the page
//! marks `<body data-player="ready">`, and `data-player="error"` from `window.onerror`), and a
//! screenshot of the player shows the robot (not a blank canvas): the plan's orange and the
//! simulation's blue both appear in the middle of the view, where no legend is.
//!
//! The humanoid's page frames the whole robot (issue 20): the player exposes the robot's box on
//! the screen (`<body data-robot-box="x0 y0 x1 y1 W H">`) and it must lie inside the view.
//!
//! The browser is `$GAITLAB_BROWSER`, or `chromium`, `chromium-browser`, `google-chrome` on
//! the PATH (Debian: `apt-get install chromium`). Without one the tests fail, unless
//! `GAITLAB_SKIP_BROWSER=1` asks to skip them (they print that they skipped and why).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::scratch;

fn find_browser() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GAITLAB_BROWSER") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for name in [
        "chromium",
        "chromium-browser",
        "google-chrome",
        "google-chrome-stable",
    ] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// The browser, or `None` when `GAITLAB_SKIP_BROWSER=1` asks to skip (said on standard
/// error). Without a browser and without that variable the test fails.
fn browser_or_skip(test: &str) -> Option<PathBuf> {
    if std::env::var("GAITLAB_SKIP_BROWSER").is_ok_and(|v| v == "1") {
        eprintln!("{test}: skipped: GAITLAB_SKIP_BROWSER=1");
        return None;
    }
    Some(find_browser().unwrap_or_else(|| {
        panic!(
            "{test}: no browser found (GAITLAB_BROWSER, chromium, chromium-browser, \
             google-chrome on the PATH): install one (Debian: apt-get install -y chromium), or \
             set GAITLAB_SKIP_BROWSER=1 to skip this test"
        )
    }))
}

/// Runs headless Chromium on `url` with `args` and a fresh profile; returns its standard
/// output. A browser that does not finish within two minutes is killed (the test fails).
fn chromium(exe: &Path, profile: &Path, url: &str, args: &[String]) -> String {
    let _ = std::fs::remove_dir_all(profile);
    let mut child = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{}: cannot start: {e}", exe.display()));
    // The DOM is larger than a pipe's buffer: read it while the browser writes.
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut out = String::new();
        use std::io::Read;
        stdout.read_to_string(&mut out).map(|_| out)
    });
    let limit = Instant::now() + Duration::from_secs(120);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{} {url}: {status}", exe.display());
            return reader.join().unwrap().unwrap();
        }
        if Instant::now() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{} did not finish on {url}", exe.display());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// An attribute of the `<body>` element in a dumped DOM.
fn body_attr(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(tag[i..i + tag[i..].find('"')?].to_string())
}

/// RGB pixels of a PNG file, with its width and height.
fn read_png(path: &Path) -> (Vec<[u8; 3]>, usize, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (px, info.width as usize, info.height as usize)
}

/// Opens `page` at `url`, checks that no script error was raised and that the player drew its
/// first frame; returns the DOM.
fn loads_without_errors(exe: &Path, profile: &Path, page: &Path, url: &str) -> String {
    let dom = chromium(exe, profile, url, &["--dump-dom".to_string()]);
    // window.onerror writes every script error into this element.
    let errors = dom
        .find("id=\"js-errors\"")
        .and_then(|i| {
            let rest = &dom[i..];
            let open = rest.find('>')? + 1;
            Some(rest[open..open + rest[open..].find("</div>")?].to_string())
        })
        .unwrap_or_else(|| panic!("{}: no error box in the DOM", page.display()));
    assert_eq!(errors.trim(), "", "{}: script errors", page.display());
    assert_eq!(
        body_attr(&dom, "data-player").as_deref(),
        Some("ready"),
        "{}: the player did not draw its first frame",
        page.display()
    );
    dom
}

#[test]
fn report_pages_render_in_headless_chromium() {
    let Some(exe) = browser_or_skip("report_pages_render_in_headless_chromium") else {
        return;
    };
    let dir = scratch("main");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("-q")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pages = [
        dir.join("report/index.html"),
        dir.join("report/nominal/index.html"),
    ];
    let profile = dir.join("profile");
    for page in &pages {
        assert!(page.exists(), "{} was not written", page.display());
        let url = format!("file://{}?t=2.45&full=1", page.display());
        let dom = loads_without_errors(&exe, &profile, page, &url);
        // Both motions drawn: the robot is 7 segments, 8 joints, 3 boxes and the reaction
        // arrow, some 30 primitives at least (a box shows 3 faces, a wireframe 12 edges).
        let drawn = body_attr(&dom, "data-primitives").unwrap();
        for key in ["plan", "simulation"] {
            let n: usize = drawn
                .split(' ')
                .find_map(|kv| kv.strip_prefix(&format!("{key}:")))
                .unwrap_or_else(|| panic!("{}: {key} not drawn ({drawn})", page.display()))
                .parse()
                .unwrap();
            assert!(n >= 20, "{}: {key}: {n} primitives", page.display());
        }
        robot_in_view(&dom, page, 0.25);

        let shot = dir.join("shot.png");
        let _ = std::fs::remove_file(&shot);
        chromium(
            &exe,
            &profile,
            &url,
            &[
                format!("--screenshot={}", shot.display()),
                "--window-size=1200,800".into(),
            ],
        );
        let (px, w, h) = read_png(&shot);
        assert_eq!(px.len(), w * h);
        // The middle of the view (no legend, readout or controls there): the robot.
        let (mut blue, mut orange, mut n) = (0usize, 0usize, 0usize);
        let mut lum = (0.0f64, 0.0f64);
        for y in h / 5..h * 3 / 5 {
            for x in w * 3 / 10..w * 7 / 10 {
                let [r, g, b] = px[y * w + x].map(i32::from);
                if b > r + 50 && b > g + 10 {
                    blue += 1;
                }
                if r > 180 && r > b + 90 && g > 40 {
                    orange += 1;
                }
                let l = 0.3 * r as f64 + 0.59 * g as f64 + 0.11 * b as f64;
                lum.0 += l;
                lum.1 += l * l;
                n += 1;
            }
        }
        let mean = lum.0 / n as f64;
        let sd = (lum.1 / n as f64 - mean * mean).max(0.0).sqrt();
        eprintln!(
            "{}: {drawn}; {blue} blue, {orange} orange px of {n}, sd {sd:.1}",
            page.display()
        );
        assert!(
            sd > 15.0,
            "{}: the view is nearly uniform (sd {sd:.1})",
            page.display()
        );
        assert!(
            blue > n / 200,
            "{}: no simulated robot ({blue} blue px of {n})",
            page.display()
        );
        assert!(
            orange > n / 1000,
            "{}: no plan ({orange} orange px of {n})",
            page.display()
        );
    }
}

/// Every page `gaitlab validate` writes loads and draws, the drop test's (plan only) and another
/// robot's included.
#[test]
fn every_validate_page_loads_in_headless_chromium() {
    let Some(exe) = browser_or_skip("every_validate_page_loads_in_headless_chromium") else {
        return;
    };
    let dir = scratch("validate");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("-q")
        .arg("validate")
        .arg(root.join("impact_drop.toml"))
        .arg(root.join("longleg.toml"))
        .arg("-o")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let profile = dir.join("profile");
    let mut pages = vec![dir.join("report/index.html")];
    for name in ["impact_drop", "longleg"] {
        pages.push(dir.join("report").join(name).join("index.html"));
    }
    for page in &pages {
        assert!(page.exists(), "{} was not written", page.display());
        let url = format!("file://{}", page.display());
        loads_without_errors(&exe, &profile, page, &url);
    }
}

/// The robot's box on the screen (`data-robot-box`) lies inside the view, and fills at least
/// `fill` of its height (a robot framed as a speck is not framed).
fn robot_in_view(dom: &str, page: &Path, fill: f64) {
    let b = body_attr(dom, "data-robot-box")
        .unwrap_or_else(|| panic!("{}: no data-robot-box", page.display()));
    let v: Vec<f64> = b.split(' ').map(|x| x.parse().unwrap()).collect();
    let [x0, y0, x1, y1, w, h] = v[..] else {
        panic!("{}: data-robot-box {b}", page.display())
    };
    eprintln!("{}: robot box {b}", page.display());
    assert!(
        x0 >= 0.0 && y0 >= 0.0 && x1 <= w && y1 <= h && x0 < x1 && y0 < y1,
        "{}: the robot ({x0}..{x1} × {y0}..{y1} px) is not wholly in the {w} × {h} view",
        page.display()
    );
    assert!(
        (y1 - y0) >= fill * h,
        "{}: the robot is {:.0} px tall in a {h} px view",
        page.display(),
        y1 - y0
    );
}

/// The humanoid (1.8 m, six times SPEJBL) is framed whole on its page, in every view at the
/// start and mid-walk; a screenshot is kept for a look (`humanoid.png` in the scratch
/// directory, its path printed).
#[test]
fn the_humanoid_is_wholly_in_view_in_headless_chromium() {
    let Some(exe) = browser_or_skip("the_humanoid_is_wholly_in_view_in_headless_chromium") else {
        return;
    };
    let dir = scratch("humanoid");
    let scn = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/humanoid.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("-q")
        .arg("validate")
        .arg(&scn)
        .arg("-o")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let page = dir.join("report/humanoid/index.html");
    let profile = dir.join("profile");
    let size = "--window-size=1200,800".to_string();
    for query in [
        "t=0&full=1",
        "t=4.05&full=1",
        "t=4.05&full=1&view=side",
        "t=4.05&full=1&view=front",
        "t=2.1",
    ] {
        let url = format!("file://{}?{query}", page.display());
        let dom = chromium(
            &exe,
            &profile,
            &url,
            &["--dump-dom".to_string(), size.clone()],
        );
        assert_eq!(
            body_attr(&dom, "data-player").as_deref(),
            Some("ready"),
            "{url}"
        );
        robot_in_view(&dom, &page, 0.3);
    }
    let shot = dir.join("humanoid.png");
    let url = format!("file://{}?t=4.05&full=1", page.display());
    chromium(
        &exe,
        &profile,
        &url,
        &[format!("--screenshot={}", shot.display()), size],
    );
    let (px, w, h) = read_png(&shot);
    assert_eq!(px.len(), w * h);
    eprintln!("screenshot: {}", shot.display());
}
