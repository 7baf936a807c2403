//! Integration tests of the figure module: files, formats, determinism, odd input.

use std::f64::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};

use gaitlab::plot::{grid_size, save, save_grid, Figure, LineStyle, PlotError, Series, PNG_SIZE};

/// A fresh, unique scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-plot-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height from the IHDR chunk, after checking the PNG signature.
fn png_dims(path: &Path) -> (u32, u32) {
    let b = fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// Checks the two returned files and returns the SVG text.
fn check_outputs(paths: &[PathBuf], stem: &Path, dims: (u32, u32)) -> String {
    assert_eq!(paths.len(), 2);
    assert_eq!(paths[0], stem.with_extension("png"));
    assert_eq!(paths[1], stem.with_extension("svg"));
    assert_eq!(png_dims(&paths[0]), dims);
    let svg = fs::read_to_string(&paths[1]).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(100)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    svg
}

fn torque_figure() -> Figure {
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.005).collect();
    let tau: Vec<f64> = t.iter().map(|t| 40.0 * (2.0 * PI * t).sin()).collect();
    let tau2: Vec<f64> = t.iter().map(|t| 25.0 * (2.0 * PI * t).cos()).collect();
    Figure::new("Knee torque", "t (s)", "τ (N·m)")
        .line("left knee", t.clone(), tau)
        .dashed("right knee", t.clone(), tau2)
        .points("samples", vec![0.1, 0.5, 0.9], vec![10.0, -5.0, 3.0])
        .line_points("optimum", vec![0.0, 0.25, 0.5], vec![0.0, 20.0, 0.0])
        .hline(50.0, "+τmax")
        .hline(-50.0, "−τmax")
        .vline(0.42, "touchdown")
}

#[test]
fn writes_png_and_svg_with_labels() {
    let dir = scratch("basic");
    let stem = dir.join("knee_torque");
    let paths = save(&torque_figure(), &stem).unwrap();
    let svg = check_outputs(&paths, &stem, PNG_SIZE);
    for text in [
        "Knee torque",
        "t (s)",
        "τ (N·m)",
        "left knee",
        "right knee",
        "+τmax",
        "touchdown",
    ] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    // Only the two figures remain: the temporary files were renamed away.
    let mut names: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["knee_torque.png", "knee_torque.svg"]);
    // Parent directories are created; overwriting works.
    let nested = dir.join("a/b/fig");
    save(&torque_figure(), &nested).unwrap();
    save(&torque_figure(), &nested).unwrap();
    assert_eq!(png_dims(&nested.with_extension("png")), PNG_SIZE);
}

#[test]
fn output_is_deterministic() {
    let dir = scratch("determinism");
    let fig = torque_figure();
    let a = save(&fig, &dir.join("a")).unwrap();
    let b = save(&fig, &dir.join("b")).unwrap();
    for (pa, pb) in a.iter().zip(&b) {
        assert!(
            fs::read(pa).unwrap() == fs::read(pb).unwrap(),
            "{} differs",
            pa.display()
        );
    }
    let figs: Vec<Figure> = (0..4).map(|_| torque_figure()).collect();
    let a = save_grid(&figs, 2, "grid", &dir.join("ga")).unwrap();
    let b = save_grid(&figs, 2, "grid", &dir.join("gb")).unwrap();
    for (pa, pb) in a.iter().zip(&b) {
        assert!(
            fs::read(pa).unwrap() == fs::read(pb).unwrap(),
            "{} differs",
            pa.display()
        );
    }
}

#[test]
fn degenerate_inputs_still_render() {
    let dir = scratch("degenerate");
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let cases: Vec<(&str, Figure)> = vec![
        (
            "constant",
            Figure::new("constant", "t (s)", "q (rad)").line(
                "q",
                vec![0.0, 1.0, 2.0],
                vec![3.0; 3],
            ),
        ),
        (
            "zero",
            Figure::new("zero", "t (s)", "q (rad)").line("q", vec![1.0; 4], vec![0.0; 4]),
        ),
        (
            "nan",
            Figure::new("nan", "t (s)", "q (rad)")
                .line(
                    "q",
                    vec![0.0, 1.0, nan, 3.0, 4.0, inf],
                    vec![1.0, nan, 2.0, 3.0, -inf, 1.0],
                )
                .points("p", vec![nan, 1.0], vec![1.0, 2.0]),
        ),
        (
            "single",
            Figure::new("single", "t (s)", "q (rad)").line("q", vec![0.5], vec![0.25]),
        ),
        (
            "single_dashed",
            Figure::new("single", "t (s)", "q (rad)").dashed("q", vec![0.5], vec![0.25]),
        ),
        (
            "log_zeros",
            Figure::new("log", "f (Hz)", "|H| (-)")
                .line(
                    "H",
                    vec![0.0, 1.0, 10.0, 100.0, -5.0],
                    vec![1.0, 0.0, 0.1, 0.01, 3.0],
                )
                .hline(0.0, "zero")
                .log_log(),
        ),
        (
            "log_narrow",
            Figure::new("log", "f (Hz)", "y (-)")
                .line("y", vec![2.0, 3.0], vec![5.0, 5.0])
                .log_x()
                .log_y(),
        ),
        (
            "log_wide",
            Figure::new("log", "f (Hz)", "y (-)")
                .line("y", vec![1e-200, 1e200], vec![1e-30, 1e30])
                .log_log(),
        ),
        (
            "one_empty",
            Figure::new("one empty", "t (s)", "q (rad)")
                .line("empty", Vec::<f64>::new(), Vec::<f64>::new())
                .line("q", vec![0.0, 1.0], vec![0.0, 1.0])
                .line("mismatched", vec![0.0, 1.0, 2.0], vec![1.0]),
        ),
        (
            "huge",
            Figure::new("huge", "x (m)", "y (m)").line(
                "h",
                vec![-1e299, 1e299],
                vec![1e299, -1e299],
            ),
        ),
        (
            "tiny",
            Figure::new("tiny", "x (m)", "y (m)").line(
                "t",
                vec![1.0, 1.0 + 1e-14],
                vec![1e-310, 2e-310],
            ),
        ),
        (
            "ranges",
            Figure::new("explicit ranges", "t (s)", "q (rad)")
                .line("q", vec![-1e6, 0.0, 0.5, 1e6], vec![1e6, 0.2, 0.7, -1e6])
                .vline(5.0, "outside")
                .x_range(0.0, 1.0)
                .y_range(1.0, 0.0),
        ),
        (
            "bad_ranges",
            Figure::new("bad ranges", "t (s)", "q (rad)")
                .line("q", vec![1.0, 2.0], vec![1.0, 2.0])
                .x_range(nan, 1.0)
                .y_range(3.0, 3.0),
        ),
        (
            "cop",
            Figure::new("CoP in foot", "x (mm)", "y (mm)")
                .polygon(
                    vec![(-50.0, -40.0), (150.0, -40.0), (150.0, 40.0), (-50.0, 40.0)],
                    "sole",
                )
                .line_points("CoP", vec![-20.0, 30.0, 120.0], vec![5.0, -3.0, 2.0])
                .equal_aspect(),
        ),
        (
            "polygon_only",
            Figure::new("sole", "x (mm)", "y (mm)")
                .polygon(vec![(0.0, 0.0), (1.0, 0.0), (0.0, 2.0)], "")
                .equal_aspect(),
        ),
        (
            "colors",
            Figure::new("", "", "")
                .series(
                    Series::new("a", vec![0.0, 1.0], vec![0.0, 1.0], LineStyle::Solid)
                        .with_color(123),
                )
                .series(Series::new(
                    "",
                    vec![0.0, 1.0],
                    vec![1.0, 0.0],
                    LineStyle::SolidWithPoints,
                )),
        ),
    ];
    for (name, fig) in cases {
        let stem = dir.join(name);
        // Rendered on a worker thread so that a hang fails the test instead of blocking it.
        let (tx, rx) = std::sync::mpsc::channel();
        let (f, s) = (fig.clone(), stem.clone());
        std::thread::spawn(move || tx.send(save(&f, &s)));
        let paths = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("{name}: rendering hung or panicked"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let svg = check_outputs(&paths, &stem, PNG_SIZE);
        assert!(svg.contains(&fig.title), "{name}");
    }
}

#[test]
fn all_empty_is_an_error_and_writes_nothing() {
    let dir = scratch("empty");
    let nan = f64::NAN;
    let figs = [
        Figure::new("no series", "t (s)", "q (rad)"),
        Figure::new("empty", "t (s)", "q (rad)")
            .line("q", Vec::<f64>::new(), Vec::<f64>::new())
            .hline(1.0, "ref"),
        Figure::new("nan", "t (s)", "q (rad)").line("q", vec![nan, 1.0], vec![0.0, nan]),
        Figure::new("log", "t (s)", "q (rad)")
            .line("q", vec![1.0, 2.0], vec![0.0, -1.0])
            .log_y(),
    ];
    for (i, fig) in figs.iter().enumerate() {
        let err = save(fig, &dir.join(format!("f{i}"))).unwrap_err();
        assert!(
            matches!(err, PlotError::EmptyData(_)),
            "{}: {err}",
            fig.title
        );
        assert!(err.to_string().contains("no drawable data"));
    }
    assert!(matches!(
        save_grid(&figs, 2, "empty grid", &dir.join("g")),
        Err(PlotError::EmptyData(_))
    ));
    assert!(matches!(
        save_grid(&[], 3, "nothing", &dir.join("g")),
        Err(PlotError::EmptyData(_))
    ));
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn grid_of_small_multiples() {
    let dir = scratch("grid");
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let mut figs: Vec<Figure> = (0..12)
        .map(|j| {
            let q: Vec<f64> = t
                .iter()
                .map(|t| (2.0 * PI * t + j as f64).sin() * (j + 1) as f64)
                .collect();
            Figure::new(format!("joint {j}"), "t (s)", "q (rad)")
                .line("q", t.clone(), q)
                .hline(j as f64, "limit")
        })
        .collect();
    figs[7] = Figure::new("joint 7", "t (s)", "q (rad)"); // an empty cell
    let stem = dir.join("joints");
    let paths = save_grid(&figs, 3, "Joint trajectories", &stem).unwrap();
    let dims = grid_size(12, 3);
    assert!(dims.1 > PNG_SIZE.1, "grid height grows with rows: {dims:?}");
    let svg = check_outputs(&paths, &stem, dims);
    assert!(svg.contains("Joint trajectories"));
    for j in 0..12 {
        assert!(svg.contains(&format!("joint {j}")));
    }
    assert!(svg.contains("(no data)"));
    // Odd column counts are clamped rather than rejected.
    let paths = save_grid(&figs[..2], 0, "", &dir.join("zero_cols")).unwrap();
    assert_eq!(png_dims(&paths[0]), grid_size(2, 0));
    let paths = save_grid(&figs[..2], 10, "wide", &dir.join("many_cols")).unwrap();
    assert_eq!(png_dims(&paths[0]), grid_size(2, 10));
}

#[test]
fn io_errors_are_reported_with_the_path() {
    let dir = scratch("io");
    let blocker = dir.join("blocker");
    fs::write(&blocker, b"not a directory").unwrap();
    let err = save(&torque_figure(), &blocker.join("fig")).unwrap_err();
    match &err {
        PlotError::Io { path, .. } => assert_eq!(path, &blocker),
        other => panic!("expected an I/O error, got {other}"),
    }
    assert!(err.to_string().contains("blocker"));
}
