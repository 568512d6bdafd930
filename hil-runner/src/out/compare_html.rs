//! `compare.html`: a comparison on one self-contained page, like report.html (inline SVG and
//! style, nothing fetched): whether the verdicts and figures agree, every run's verdict and
//! cause, the figures side by side with the differing ones marked, every run's true path on
//! one map (route.svg's drawing: the track, the mocap dead zones, the planned route) in its
//! own colour, and the instant the runs part with each run's trace records around it.

use std::fmt::Write;

use track::{escape_xml, MapSvg, PathStyle, Point, Track};

use crate::model::compare::{Comparison, FigureComparison};
use crate::model::trace::TraceStep;
use crate::model::verdict::{verdict_name, Verdict};
use crate::model::world::PathSample;
use crate::out::decimate::{self, MAX_DRAWN};
use crate::out::plots::ROBOT_COLOURS;

/// What the page shows besides the comparison: the map of the reference run's set-up and
/// every run's true path.
pub struct ComparePage<'a> {
    pub comparison: &'a Comparison,
    pub track: &'a Track,
    pub planned: &'a [Point],
    /// Mocap dead-zone cells (centre x, centre y, side) for the reference run's markers.
    pub dead_cells: &'a [(f64, f64, f64)],
    /// Each run's true path, in the order of `comparison.runs`.
    pub paths: Vec<&'a [PathSample]>,
}

/// Run `i`'s colour on the map and in the tables.
pub fn run_colour(i: usize) -> &'static str {
    ROBOT_COLOURS[i % ROBOT_COLOURS.len()]
}

/// The page.
pub fn compare_html(page: &ComparePage) -> String {
    let c = page.comparison;
    let mut h = String::with_capacity(64 * 1024);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{} — compare · hil-runner</title>\n<style>{STYLE}</style></head><body>\n\
         <header><h1>{} · seed {}</h1>\n",
        escape_xml(&c.scenario),
        escape_xml(&c.scenario),
        c.seed
    );
    let differing: Vec<&str> = c
        .figures
        .iter()
        .filter(|f| f.differs)
        .map(|f| f.name.as_str())
        .collect();
    let _ =
        writeln!(
        h,
        "<div id=\"outcome\" class=\"verdict {}\" data-exit=\"{}\">verdicts {}; {}</div></header>",
        if c.exit_code == 0 { "ok" } else { "bad" },
        c.exit_code,
        if c.verdicts_agree { "agree" } else { "disagree" },
        if differing.is_empty() {
            "every figure within its tolerance".to_string()
        } else {
            escape_xml(&format!("beyond tolerance: {}", differing.join(", ")))
        }
    );
    runs_section(&mut h, c);
    figures_section(&mut h, c);
    let _ = writeln!(
        h,
        "<section><h2>Paths</h2><div id=\"map\" class=\"plot\">{}</div></section>",
        map_svg(page)
    );
    parting_section(&mut h, c);
    h.push_str("</body></html>\n");
    h
}

/// The runs: verdict, when, cause, where each parted from the reference run, its report.
fn runs_section(h: &mut String, c: &Comparison) {
    h.push_str(
        "<section><h2>Runs</h2><table id=\"runs\"><tr><th>run</th><th>firmware</th><th>clock</th>\
         <th>verdict</th><th>at</th><th>cause</th><th>parted from the reference</th></tr>\n",
    );
    for (i, r) in c.runs.iter().enumerate() {
        let parted = match (i, r.parted_at_s) {
            (0, _) => "the reference run".to_string(),
            (_, Some(t)) => format!("t = {t:.2} s"),
            (_, None) => "never".to_string(),
        };
        let _ = writeln!(
            h,
            "<tr class=\"{}\" data-run=\"{}\"><td><span class=\"swatch\" style=\"background:{}\"></span>\
             <a href=\"runs/{}/report.html\">{}</a></td><td><code>{}</code></td><td>{}</td>\
             <td class=\"v\">{}</td><td>{:.2} s</td><td>{}</td><td>{}</td></tr>",
            if r.verdict == Verdict::Passed { "ok" } else { "bad" },
            escape_xml(&r.label),
            run_colour(i),
            escape_xml(&r.label),
            escape_xml(&r.label),
            escape_xml(&r.firmware),
            r.clock,
            escape_xml(&verdict_name(r.verdict)),
            r.verdict_at_s,
            escape_xml(&r.cause),
            parted
        );
    }
    h.push_str("</table></section>\n");
}

/// The figures: a row each, a column per run, its series' cells marked when it differs.
fn figures_section(h: &mut String, c: &Comparison) {
    h.push_str(
        "<section><h2>Figures</h2><table id=\"figures\"><tr><th>figure</th><th>tolerance</th>",
    );
    for (i, r) in c.runs.iter().enumerate() {
        let _ = write!(
            h,
            "<th class=\"run\" data-colour=\"{}\"><span class=\"swatch\" style=\"background:{}\"></span>{}</th>",
            run_colour(i),
            run_colour(i),
            escape_xml(&r.label)
        );
    }
    h.push_str("</tr>\n");
    for f in &c.figures {
        let _ = write!(
            h,
            "<tr data-figure=\"{}\"{}><th>{}{}</th><td>{} + {:.0} %</td>",
            escape_xml(&f.name),
            if f.differs { " class=\"differs\"" } else { "" },
            escape_xml(&f.name),
            if f.counted {
                ""
            } else {
                " <small>(not counted: measured by telemetry arrival on the real clock)</small>"
            },
            escape_xml(format!("{} {}", f.abs, f.unit).trim()),
            f.rel * 100.0
        );
        for (r, v) in c.runs.iter().zip(&f.values) {
            let _ = write!(
                h,
                "<td{}>{}</td>",
                if series_differs(f, &r.series) {
                    " class=\"differs\""
                } else {
                    ""
                },
                v.map_or_else(|| "—".to_string(), |v| format!("{v:.3}"))
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str(
        "</table><p class=\"none\">A series (one firmware on one clock, its repeats together) \
         differs when its values' range lies further from the reference series' than the \
         tolerance (its cells marked).</p></section>\n",
    );
}

fn series_differs(f: &FigureComparison, series: &str) -> bool {
    f.series.iter().any(|s| s.series == series && s.differs)
}

/// The map: the track, the dead zones, the planned route and every run's true path.
fn map_svg(page: &ComparePage) -> String {
    let planned = decimate::path(page.planned, MAX_DRAWN);
    let mut map = MapSvg::new(page.track)
        .title(&format!(
            "{} · seed {}: every run's true path",
            page.comparison.scenario, page.comparison.seed
        ))
        .shade_cells(page.dead_cells, "mocap dead zone")
        .polyline(&planned, PathStyle::planned(), "planned route");
    for (i, (run, path)) in page.comparison.runs.iter().zip(&page.paths).enumerate() {
        let points: Vec<Point> = path.iter().map(|s| Point { x: s.x, y: s.y }).collect();
        let style = PathStyle {
            colour: run_colour(i).into(),
            width_px: 2.0,
            dashed: false,
        };
        map = map.polyline(&decimate::path(&points, MAX_DRAWN), style, &run.label);
    }
    crate::out::report_html::inline_svg(&map.finish()).to_string()
}

/// The first parting and both runs' records around it.
fn parting_section(h: &mut String, c: &Comparison) {
    h.push_str("<section id=\"parting\"><h2>Where the runs part</h2>");
    let Some(p) = &c.parting else {
        let _ = writeln!(
            h,
            "<p class=\"none\">No run's true position parted from the reference run's by more \
             than {:.2} m.</p></section>",
            c.parting_threshold_m
        );
        return;
    };
    let _ = write!(
        h,
        "<p id=\"parting-at\" data-t=\"{}\"><code>{}</code> parts from <code>{}</code> {:.3} s after \
         the first waypoint (its t = {:.3} s, the reference run's t = {:.3} s): {:.3} m apart \
         (threshold {:.2} m), at ({:.3}, {:.3}) against ({:.3}, {:.3}).</p>\
         <div class=\"sides\">",
        p.t_s,
        escape_xml(&p.run),
        escape_xml(&p.reference_run),
        p.since_start_s,
        p.t_s,
        p.reference_t_s,
        p.distance_m,
        c.parting_threshold_m,
        p.pose[0],
        p.pose[1],
        p.reference_pose[0],
        p.reference_pose[1]
    );
    records(
        h,
        "parting-reference",
        &p.reference_run,
        &p.reference_records,
    );
    records(h, "parting-run", &p.run, &p.records);
    h.push_str("</div></section>\n");
}

/// One run's records around the parting, a line each as in trace.jsonl.
fn records(h: &mut String, id: &str, run: &str, steps: &[TraceStep]) {
    let _ = write!(
        h,
        "<div><h3>{}</h3><ol id=\"{id}\" class=\"events\">",
        escape_xml(run)
    );
    for s in steps {
        let line = serde_json::to_string(s).unwrap_or_default();
        let _ = writeln!(
            h,
            "<li><span class=\"t\">{:9.3}</span> {}</li>",
            s.t,
            escape_xml(&line)
        );
    }
    if steps.is_empty() {
        h.push_str("<li class=\"none\">no records</li>");
    }
    h.push_str("</ol></div>");
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1400px;padding:0 1em;color:#222}\
h1{margin:0}h2{border-bottom:1px solid #ccc;padding-bottom:.2em}\
.verdict{font-size:1.3em;padding:.5em .8em;border-radius:6px;margin:.6em 0}\
.verdict.ok{background:#dff3dc;border:1px solid #1a9641}.verdict.bad{background:#fbe0de;border:1px solid #d6261b}\
table{border-collapse:collapse}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left}\
tr.bad td.v{background:#fbe0de}td.differs{background:#fbe0de;font-weight:bold}\
.swatch{display:inline-block;width:.8em;height:.8em;margin-right:.4em;border-radius:2px}\
.plot svg{max-width:100%;height:auto}.sides{display:flex;gap:1em}.sides>div{flex:1;min-width:0}\
.events{max-height:28em;overflow:auto;font-family:monospace;font-size:.8em;background:#f7f7f7;padding:.5em 2.5em;word-break:break-all}\
.events .t{color:#777}.none{color:#777;font-style:italic}";
