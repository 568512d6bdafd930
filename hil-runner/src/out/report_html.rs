//! `report.html`: one self-contained page per run, to open from the run
//! directory with no network: the verdict and its cause, the figures, the
//! assertions table, both plots (`route.svg` and `errors.svg` inlined), the
//! events timeline from the trace, the firmware log's tail and the command
//! line that reproduces the run. Inline SVG and style, a few lines of inline
//! script (the events filter); nothing is fetched.

use std::fmt::Write;

use track::escape_xml;

use crate::model::summary::Summary;
use crate::model::trace::TraceStep;

/// Events listed at most (a run that floods them says how many were left out).
const MAX_EVENTS: usize = 2000;
/// Firmware log lines shown when the summary has no tail of its own.
const LOG_TAIL_LINES: usize = 40;

/// What the report shows.
pub struct RunReport<'a> {
    pub summary: &'a Summary,
    /// Every step of the run (several robots: every robot's, in time order).
    pub trace: &'a [&'a TraceStep],
    /// The firmware's console (`firmware.log`), when it has one.
    pub console: Option<&'a str>,
    /// `route.svg` and `errors.svg` as written.
    pub route_svg: &'a str,
    pub errors_svg: &'a str,
}

/// An SVG document as an inline element: without its XML declaration.
pub fn inline_svg(svg: &str) -> &str {
    let s = svg.trim_start();
    match (s.starts_with("<?xml"), s.find("?>")) {
        (true, Some(end)) => s[end + 2..].trim_start(),
        _ => s,
    }
}

/// The command that reproduces the run: the one recorded, else one rebuilt
/// from the scenario's name, firmware, clock, seed and overrides.
pub fn reproduce_command(summary: &Summary) -> String {
    if let Some(command) = &summary.command {
        return command.clone();
    }
    let mut c = format!(
        "hil-runner run fixtures/scenarios/{}.toml --firmware {} --clock {} --seed {}",
        summary.scenario, summary.firmware, summary.clock, summary.seed
    );
    for o in summary.overrides.iter().filter(|o| !o.starts_with("seed=")) {
        let _ = write!(c, " --set {o}");
    }
    c
}

/// The log lines to show: the summary's tail, else the console's last lines.
fn log_tail(summary: &Summary, console: Option<&str>) -> Vec<String> {
    if !summary.firmware_log_tail.is_empty() {
        return summary.firmware_log_tail.clone();
    }
    let Some(log) = console else {
        return Vec::new();
    };
    let lines: Vec<&str> = log.lines().collect();
    lines[lines.len().saturating_sub(LOG_TAIL_LINES)..]
        .iter()
        .map(|l| l.to_string())
        .collect()
}

/// The page.
pub fn report_html(r: &RunReport) -> String {
    let s = r.summary;
    let verdict = crate::model::verdict::verdict_name(s.verdict);
    let e = &s.cross_track_error_m;
    let mut h = String::with_capacity(64 * 1024 + r.route_svg.len() + r.errors_svg.len());
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{} — {} · hil-runner report</title>\n<style>{STYLE}</style></head><body>\n",
        escape_xml(&s.scenario),
        escape_xml(&verdict)
    );
    let _ = write!(
        h,
        "<header><h1>{}</h1><p class=\"meta\">firmware <code>{}</code> · {} clock · network {} · seed {} · \
         {:.1} s run time (wall {:.2} s)</p>\n\
         <div id=\"verdict\" class=\"verdict {}\" data-verdict=\"{}\"><span class=\"name\">{}</span> \
         at t = {:.1} s — <span id=\"cause\">{}</span></div></header>\n",
        escape_xml(&s.scenario),
        escape_xml(&s.firmware),
        escape_xml(&s.clock),
        escape_xml(&s.network),
        s.seed,
        s.duration_s,
        s.wall_s,
        if s.verdict == crate::model::verdict::Verdict::Passed {
            "ok"
        } else {
            "bad"
        },
        escape_xml(&verdict),
        escape_xml(&verdict),
        s.verdict_at_s,
        escape_xml(&s.cause)
    );
    if !s.warnings.is_empty() {
        h.push_str("<section><h2>Warnings</h2><ul id=\"warnings\">");
        for w in &s.warnings {
            let _ = write!(h, "<li>{}</li>", escape_xml(w));
        }
        h.push_str("</ul></section>\n");
    }
    robots_section(&mut h, s);
    let _ = write!(
        h,
        "<section><h2>Figures</h2><table class=\"figures\">\
         <tr><th>cross-track max / mean / p95</th><td>{:.3} / {:.3} / {:.3} m</td></tr>\
         <tr><th>waypoints fed</th><td>{}</td></tr>\
         <tr><th>completed</th><td>{}</td></tr>\
         <tr><th>lane departures</th><td>{}</td></tr>",
        e.max, e.mean, e.p95, s.waypoints_sent, s.completed, s.lane_departures
    );
    if let Some(est) = &s.estimate_error_m {
        let _ = write!(
            h,
            "<tr><th>estimate error max / mean</th><td>{:.3} / {:.3} m</td></tr>",
            est.max, est.mean
        );
    }
    if let (Some(lag), Some(est)) = (s.estimate_lag_s, &s.estimate_error_at_lag_m) {
        let _ = write!(
            h,
            "<tr><th>estimate age; error at its age max / mean</th>\
             <td id=\"estimate-age\">{lag:.2} s; {:.3} / {:.3} m</td></tr>",
            est.max, est.mean
        );
    }
    let m = &s.mocap;
    let _ = write!(
        h,
        "<tr><th>mocap requests / replies / dropped / untracked</th><td>{} / {} / {} / {}</td></tr>\
         <tr><th>longest untracked</th><td>{:.2} s</td></tr></table></section>",
        m.requests, m.replies, m.dropped, m.untracked, m.longest_untracked_s
    );
    h.push_str(
        "<section><h2>Assertions</h2><table id=\"assertions\" class=\"assertions\">\
         <tr><th>assertion</th><th>value</th><th>limit</th><th></th></tr>\n",
    );
    for a in &s.assertions {
        let _ = writeln!(
            h,
            "<tr class=\"{}\"><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{}</td></tr>",
            if a.ok { "ok" } else { "bad" },
            escape_xml(&a.name),
            a.value,
            a.limit,
            if a.ok { "ok" } else { "FAIL" }
        );
    }
    if s.assertions.is_empty() {
        h.push_str("<tr><td colspan=\"4\">no assertions</td></tr>\n");
    }
    h.push_str("</table></section>\n");
    if let Some(failure) = &s.firmware_failure {
        let _ = writeln!(
            h,
            "<section><h2>Firmware failure</h2><pre class=\"log\">{}</pre></section>",
            escape_xml(failure)
        );
    }
    let _ = write!(
        h,
        "<section><h2>Route</h2><div id=\"route-plot\" class=\"plot\">{}</div></section>\n\
         <section><h2>Errors over time</h2><div id=\"errors-plot\" class=\"plot\">{}</div></section>\n",
        inline_svg(r.route_svg),
        inline_svg(r.errors_svg)
    );
    events_section(&mut h, r.trace);
    let tail = log_tail(s, r.console);
    h.push_str("<section><h2>Firmware log (tail)</h2>");
    if tail.is_empty() {
        h.push_str("<p class=\"none\">no firmware log for this run</p>");
    } else {
        let _ = write!(
            h,
            "<pre id=\"firmware-log\" class=\"log\">{}</pre>",
            escape_xml(&tail.join("\n"))
        );
    }
    h.push_str("</section>\n");
    let _ = write!(
        h,
        "<section><h2>Reproduce</h2><pre id=\"command\" class=\"command\">{}</pre></section>",
        escape_xml(&reproduce_command(s))
    );
    let _ = write!(h, "<script>{SCRIPT}</script>\n</body></html>\n");
    h
}

/// Several robots: a row per robot (its verdict, figures and cause) and the world's figures.
fn robots_section(h: &mut String, s: &Summary) {
    if s.robots.is_empty() {
        return;
    }
    h.push_str(
        "<section><h2>Robots</h2><table id=\"robots\" class=\"assertions\">\
         <tr><th>robot</th><th>agent</th><th>address</th><th>firmware</th><th>verdict</th>\
         <th>cross-track max / mean</th><th>completed</th><th>cause</th></tr>\n",
    );
    for r in &s.robots {
        let verdict = crate::model::verdict::verdict_name(r.verdict);
        let _ = writeln!(
            h,
            "<tr class=\"{}\" data-robot=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td><code>{}</code></td>\
             <td>{}</td><td>{:.3} / {:.3} m</td><td>{}</td><td>{}</td></tr>",
            if r.verdict == crate::model::verdict::Verdict::Passed { "ok" } else { "bad" },
            escape_xml(r.robot.as_deref().unwrap_or("")),
            escape_xml(r.robot.as_deref().unwrap_or("")),
            r.agent.unwrap_or(0),
            escape_xml(r.address.as_deref().unwrap_or("")),
            escape_xml(&r.firmware),
            escape_xml(&verdict),
            r.cross_track_error_m.max,
            r.cross_track_error_m.mean,
            r.completed,
            escape_xml(&r.cause),
        );
    }
    h.push_str("</table>");
    if let Some(w) = &s.world {
        let _ = write!(
            h,
            "<p id=\"world\">World: {}.</p>",
            escape_xml(&crate::out::report::world_words(w))
        );
    }
    h.push_str("</section>\n");
}

fn events_section(h: &mut String, trace: &[&TraceStep]) {
    let total: usize = trace.iter().map(|s| s.events.len()).sum();
    let _ = write!(
        h,
        "<section><h2>Events ({total})</h2>\
         <input id=\"events-filter\" type=\"search\" placeholder=\"filter events\">\
         <ol id=\"events\" class=\"events\">"
    );
    let events = trace
        .iter()
        .flat_map(|s| s.events.iter().map(move |e| (s.t, s.robot.as_deref(), e)));
    for (t, robot, e) in events.take(MAX_EVENTS) {
        let who = robot.map_or(String::new(), |r| {
            format!("<span class=\"robot\">{}</span> ", escape_xml(r))
        });
        let _ = writeln!(
            h,
            "<li><span class=\"t\">{t:9.3}</span> {who}{}</li>",
            escape_xml(e)
        );
    }
    h.push_str("</ol>");
    if total > MAX_EVENTS {
        let _ = write!(
            h,
            "<p class=\"none\">… and {} more in trace.jsonl</p>",
            total - MAX_EVENTS
        );
    }
    if total == 0 {
        h.push_str("<p class=\"none\">no events</p>");
    }
    h.push_str("</section>\n");
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#222}\
h1{margin:0}h2{border-bottom:1px solid #ccc;padding-bottom:.2em}.meta{color:#555}\
.verdict{font-size:1.3em;padding:.5em .8em;border-radius:6px;margin:.6em 0}\
.verdict.ok{background:#dff3dc;border:1px solid #1a9641}.verdict.bad{background:#fbe0de;border:1px solid #d6261b}\
.verdict .name{font-weight:bold;text-transform:uppercase}\
table{border-collapse:collapse}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left}\
tr.bad td{background:#fbe0de}tr.ok td:last-child{color:#1a9641}\
.plot svg{max-width:100%;height:auto}.events{max-height:24em;overflow:auto;font-family:monospace;font-size:.9em;background:#f7f7f7;padding:.5em 2.5em}\
.events .t{color:#777}.log,.command{background:#111;color:#eee;padding:.6em;overflow:auto;white-space:pre-wrap}\
.none{color:#777;font-style:italic}";

const SCRIPT: &str = "(function(){var f=document.getElementById('events-filter');if(!f)return;\
f.addEventListener('input',function(){var q=f.value.toLowerCase();\
document.querySelectorAll('#events li').forEach(function(li){\
li.style.display=li.textContent.toLowerCase().indexOf(q)<0?'none':'';});});})();";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_svg_inlined_without_its_declaration() {
        assert_eq!(escape_xml("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        assert_eq!(
            inline_svg("<?xml version=\"1.0\"?>\n<svg/>"),
            "<svg/>",
            "the declaration is dropped"
        );
        assert_eq!(inline_svg("<svg/>"), "<svg/>");
    }
}
