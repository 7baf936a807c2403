//! Writing the pages: the HTML skeleton every page shares (inline style, the script-error
//! hook, the player's markup, data and script), and small builders for tables, headline
//! numbers and figures. Nothing is loaded from anywhere: the style and the player are compiled
//! in from `report.css` and `player.js` beside this file; figures are the PNGs beside the page,
//! referenced by relative paths.

use std::fmt::Write;
use std::path::Path;

/// The page style.
pub const CSS: &str = include_str!("report.css");
/// The player.
pub const PLAYER_JS: &str = include_str!("player.js");

/// Installed before anything else runs: a script error (also a syntax error of the player)
/// is shown on the page and marked on `<body data-player="error">`, where the browser test
/// reads it.
const ERROR_HOOK: &str = r#"window.onerror = function (msg, src, line, col) {
  var b = document.body; if (!b) return false;
  b.setAttribute('data-player', 'error');
  var e = document.getElementById('js-errors');
  if (e) { e.hidden = false; e.textContent += 'script error: ' + msg + ' (line ' + line + ':' + col + ')\n'; }
  return false;
};
window.addEventListener('unhandledrejection', function (ev) { if (window.onerror) window.onerror(String(ev.reason), '', 0, 0); });"#;

/// Escapes text for HTML content and attribute values.
pub fn esc(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            _ => s.push(c),
        }
    }
    s
}

/// A path as a relative URL (forward slashes, each component percent-encoded where needed).
pub fn href(path: &Path) -> String {
    let parts: Vec<String> = path
        .components()
        .map(|c| {
            let s = c.as_os_str().to_string_lossy();
            let mut out = String::new();
            for b in s.bytes() {
                if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                    out.push(b as char);
                } else {
                    let _ = write!(out, "%{b:02X}");
                }
            }
            if s == ".." {
                "..".to_string()
            } else {
                out
            }
        })
        .collect();
    parts.join("/")
}

/// A whole page: `body` is HTML; `player` is the player's JSON data when the page has one.
pub fn page(title: &str, body: &str, player: Option<&str>) -> String {
    let mut s = String::with_capacity(body.len() + player.map_or(0, str::len) + 64 * 1024);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"gaitlab\">\n<title>{}</title>\n\
         <script>\n{ERROR_HOOK}\n</script>\n<style>\n{CSS}</style>\n</head>\n\
         <body data-player=\"{}\">\n<div id=\"js-errors\" hidden></div>\n<main>\n",
        esc(title),
        if player.is_some() { "loading" } else { "none" }
    );
    s.push_str(body);
    s.push_str("</main>\n");
    if let Some(json) = player {
        s.push_str("<script type=\"application/json\" id=\"player-data\">");
        s.push_str(json);
        s.push_str("</script>\n<script>\n");
        s.push_str(PLAYER_JS);
        s.push_str("</script>\n");
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// The player's markup: the 3D view with its legend and readout, the timeline, the controls.
/// `motions` are the keys of the motions in the data (`plan`, `simulation`), each with a
/// visibility box.
pub fn player_section(motions: &[(&str, &str)]) -> String {
    let mut toggles = String::new();
    for (key, label) in motions {
        let _ = write!(
            toggles,
            "<label><input type=\"checkbox\" id=\"show-{key}\" checked> {}</label>",
            esc(label)
        );
    }
    format!(
        r#"<section id="player" aria-label="walk player">
<div class="stage">
<canvas id="view" aria-label="3D view of the walk: drag to orbit, wheel or pinch to zoom"></canvas>
<div class="legend" id="legend"></div>
<div class="hint">drag: orbit · wheel / pinch: zoom · right- or shift-drag: pan · double-click: reset · space: play/pause · ←/→: step</div>
<div class="readout" id="readout"></div>
</div>
<canvas id="timeline" aria-label="timeline: half steps (R/L = foot in stance) and touchdowns; click to seek"></canvas>
<div class="controls">
<button id="play" type="button" aria-pressed="false">▶ Play</button>
<span class="group"><label for="time">time</label><input type="range" id="time" min="0" max="1000" step="1" value="0"><span id="clock"></span></span>
<span class="group"><label for="speed">speed</label><select id="speed"><option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option><option value="1" selected>1× (real time)</option><option value="2">2×</option></select></span>
<button id="full" type="button" aria-pressed="false" title="the player fills the window (Esc leaves)">⤢ full window</button>
<span class="group">view <button type="button" data-view="persp">3/4</button><button type="button" data-view="side">side</button><button type="button" data-view="front">front</button><button type="button" data-view="top">top</button></span>
<span class="group">show {toggles}<label><input type="checkbox" id="show-force" checked> reaction force</label><label><input type="checkbox" id="show-cop" checked> CoP trail</label><label><input type="checkbox" id="show-shadow" checked> shadows</label><label><input type="checkbox" id="follow" checked> follow robot</label></span>
</div>
</section>
"#
    )
}

/// A table: header cells and rows of already-formatted HTML cells. A cell whose text starts
/// with a digit, a sign or a dash placeholder is right-aligned as a number.
pub fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n<tr>");
    for h in head {
        let _ = write!(s, "<th>{h}</th>");
    }
    s.push_str("</tr>\n");
    for r in rows {
        s.push_str("<tr>");
        for c in r {
            let numeric = c
                .chars()
                .next()
                .is_some_and(|ch| ch.is_ascii_digit() || ch == '−' || ch == '-' || ch == '—');
            if numeric {
                let _ = write!(s, "<td class=\"num\">{c}</td>");
            } else {
                let _ = write!(s, "<td>{c}</td>");
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n");
    s
}

/// Headline numbers: (value, what) cards.
pub fn headline(items: &[(String, String)]) -> String {
    let mut s = String::from("<div class=\"headline\">");
    for (value, what) in items {
        let _ = write!(s, "<div><b>{value}</b><span>{what}</span></div>");
    }
    s.push_str("</div>\n");
    s
}

/// A figure: the PNG at `png` (relative URL), linked to itself and to its SVG beside it.
pub fn figure(png: &str, caption: &str) -> String {
    let svg = png.strip_suffix(".png").map(|s| format!("{s}.svg"));
    let mut s = format!(
        "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" loading=\"lazy\"></a><figcaption>{1}",
        esc(png),
        esc(caption)
    );
    if let Some(svg) = svg {
        let _ = write!(s, " — <a href=\"{}\">SVG</a>", esc(&svg));
    }
    s.push_str("</figcaption></figure>\n");
    s
}

/// A pass/fail badge.
pub fn badge(pass: bool) -> &'static str {
    if pass {
        "<span class=\"badge pass\">PASS</span>"
    } else {
        "<span class=\"badge fail\">FAIL</span>"
    }
}

/// A number with `digits` decimals, a typographic minus, or a dash when absent.
pub fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => {
            let s = format!("{x:.digits$}");
            match s.strip_prefix('-') {
                Some(rest) => format!("−{rest}"),
                None => s,
            }
        }
        _ => "—".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_links() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(
            href(Path::new("nominal/normal force.png")),
            "nominal/normal%20force.png"
        );
        assert_eq!(href(Path::new("../gait/x.png")), "../gait/x.png");
        assert_eq!(num(Some(-0.5), 2), "−0.50");
        assert_eq!(num(None, 2), "—");
    }

    #[test]
    fn page_embeds_everything_and_loads_nothing() {
        let p = page("t", "<p>x</p>", Some("{}"));
        assert!(p.contains("id=\"player-data\">{}</script>"));
        assert!(p.contains("data-player=\"loading\""));
        // No external resource: no src= or href= pointing at a script or a style.
        assert!(!p.contains("<script src"), "external script");
        assert!(!p.contains("<link"), "external style");
        assert!(!p.contains("http://") && !p.contains("https://"));
    }
}
