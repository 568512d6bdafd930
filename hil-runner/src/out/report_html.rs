//! `report.html`: one self-contained page per run, to open from the run
//! directory with no network: the verdict and its cause with the warnings beside it, the
//! figures, the assertions table, both plots (`route.svg` and `errors.svg` inlined), every
//! event in words with its time (`events.json`'s), the firmware log's tail and the command
//! line that reproduces the run. Inline SVG and style, a little inline script: the events
//! filter, and a click on an event marks its instant on the plots (a vertical line on each
//! panel over run time, a ring where the robot was on the map); nothing is fetched.
//! From a 360 px phone to a 4K screen: the plots keep their text at 12 px or more and
//! scroll sideways rather than shrink.

use std::fmt::Write;

use track::escape_xml;

use crate::model::summary::Summary;
use crate::model::timeline::RunEvent;
use crate::model::world::PathSample;
use crate::out::plots::PanelFrame;

/// Events listed at most (a run that floods them says how many were left out).
const MAX_EVENTS: usize = 2000;
/// Firmware log lines shown when the summary has no tail of its own.
const LOG_TAIL_LINES: usize = 40;

/// Points of the robot's path the page keeps for marking an instant on the map.
const MARKED_PATH_POINTS: usize = 400;

/// What the report shows.
pub struct RunReport<'a> {
    pub summary: &'a Summary,
    /// Every event of the run in words (several robots: every robot's), in time order.
    pub events: &'a [RunEvent],
    /// The firmware's console (`firmware.log`), when it has one.
    pub console: Option<&'a str>,
    /// `route.svg` as written, where it put the world, and the path drawn on it.
    pub route_svg: &'a str,
    pub route_frame: track::MapFrame,
    pub path: &'a [PathSample],
    /// `errors.svg` as written and where its panels are.
    pub errors_svg: &'a str,
    pub errors_panels: &'a [PanelFrame],
}

/// Text in the page is never under this, CSS pixels.
const SMALLEST_TEXT_PX: f64 = 12.5;

/// An SVG drawing in the page: inline, never shown narrower than keeps its smallest text
/// (`smallest_px` at its own size) at [`SMALLEST_TEXT_PX`]; its box scrolls sideways instead.
fn plot_svg(svg: &str, smallest_px: f64) -> String {
    let svg = inline_svg(svg);
    let width = svg
        .split_once("width=\"")
        .and_then(|(_, rest)| rest.split('"').next())
        .and_then(|w| w.parse::<f64>().ok());
    match (width, svg.strip_prefix("<svg ")) {
        (Some(w), Some(rest)) => format!(
            "<svg style=\"min-width:{:.0}px\" {rest}",
            (w * SMALLEST_TEXT_PX / smallest_px).ceil()
        ),
        _ => svg.to_string(),
    }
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
         <div id=\"verdict\" class=\"verdict {}\" data-verdict=\"{}\"><span class=\"name\">{}</span>\
         {} — <span id=\"cause\">{}</span>{}</div></header>\n",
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
        crate::out::report::verdict_at(s),
        escape_xml(&s.cause),
        heading_hint(&s.cause)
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
    if let Some(heading) = &s.heading_error_rad {
        let _ = write!(
            h,
            "<tr><th>estimate heading error max / mean</th><td id=\"heading-error\">{} / {} \
             <span class=\"hint\">(180° is an estimate facing backwards)</span></td></tr>",
            escape_xml(&crate::model::verdict::angle(heading.max)),
            escape_xml(&crate::model::verdict::angle(heading.mean))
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
    events_section(&mut h, r.events);
    let f = r.route_frame;
    let _ = write!(
        h,
        "<section><h2>Route</h2><p class=\"note\">The true path solid, the firmware's estimate \
         dashed, the planned route dashed grey with arrows in its direction; the arrows along the \
         paths point where the robot (and its estimate) faced. Axes in metres.</p>\
         <div id=\"route-plot\" class=\"plot map\" data-frame=\"{:.3} {:.3} {:.3}\" data-path=\"{}\">{}</div></section>\n\
         <section><h2>Errors</h2><p class=\"note\">Shaded: the mocap stalled, tracking lost, a \
         mocap dead zone, out of the lane; ticks at the bottom: faults injected. Click an event to \
         mark its instant.</p>\
         <div id=\"errors-plot\" class=\"plot\" data-panels=\"{}\">{}</div></section>\n",
        f.x0,
        f.y0,
        f.scale,
        marked_path(r.path),
        plot_svg(r.route_svg, crate::out::plots::ROUTE_SMALLEST_TEXT_PX),
        escape_xml(&serde_json::to_string(r.errors_panels).unwrap_or_default()),
        plot_svg(r.errors_svg, crate::out::plots::ERRORS_SMALLEST_TEXT_PX)
    );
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

/// Every event in words, each a link to its instant on the plots.
fn events_section(h: &mut String, events: &[RunEvent]) {
    let total = events.len();
    let _ = write!(
        h,
        "<section id=\"events-section\"><h2>Events ({total})</h2>\
         <input id=\"events-filter\" type=\"search\" placeholder=\"filter events\" aria-label=\"filter events\">\
         <ol id=\"events\" class=\"events\">"
    );
    for e in events.iter().take(MAX_EVENTS) {
        let who = e.robot.as_deref().map_or(String::new(), |r| {
            format!("<span class=\"robot\">{}</span> ", escape_xml(r))
        });
        let kind = serde_json::to_value(e.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let _ = writeln!(
            h,
            "<li class=\"{kind}\" data-t=\"{:.3}\" data-kind=\"{kind}\"><a href=\"#errors-plot\">\
             <span class=\"t\">{:.3} s</span></a> {who}<span class=\"text\">{}</span></li>",
            e.t,
            e.t,
            escape_xml(&e.text)
        );
    }
    h.push_str("</ol>");
    if total > MAX_EVENTS {
        let _ = write!(
            h,
            "<p class=\"none\">… and {} more in events.json</p>",
            total - MAX_EVENTS
        );
    }
    if total == 0 {
        h.push_str("<p class=\"none\">no events</p>");
    }
    h.push_str("</section>\n");
}

/// The path as `t x y` triples (a few hundred), for the ring an event puts on the map.
fn marked_path(path: &[PathSample]) -> String {
    let stride = path.len().div_ceil(MARKED_PATH_POINTS).max(1);
    let mut out = String::new();
    for s in path.iter().step_by(stride) {
        let _ = write!(out, "{:.2} {:.3} {:.3} ", s.t, s.x, s.y);
    }
    out.trim_end().to_string()
}

/// A cause that speaks of a heading error: what it means, after it.
fn heading_hint(cause: &str) -> &'static str {
    if cause.contains("heading") {
        " <span class=\"hint\">(heading error: how far the estimated heading is from the true one; 0° agrees, 180° faces backwards)</span>"
    } else {
        ""
    }
}

const STYLE: &str = "*{box-sizing:border-box}\
body{font-family:sans-serif;font-size:16px;margin:1em auto;max-width:1400px;padding:0 .8em;color:#222;line-height:1.4}\
h1{margin:0;font-size:1.6em;overflow-wrap:anywhere}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;font-size:1.25em}\
.meta{color:#555}.note,.hint{color:#555;font-size:.9em}\
.verdict{font-size:1.2em;padding:.5em .8em;border-radius:6px;margin:.6em 0;overflow-wrap:anywhere}\
.verdict.ok{background:#dff3dc;border:1px solid #009e73}.verdict.bad{background:#fbe0de;border:1px solid #d55e00}\
.verdict .name{font-weight:bold;text-transform:uppercase}\
section{overflow-x:auto}table{border-collapse:collapse}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left}\
tr.bad td{background:#fbe0de}tr.ok td:last-child{color:#00734f}\
.plot{overflow-x:auto;-webkit-overflow-scrolling:touch}.plot svg{display:block;width:100%;height:auto}\
.events{max-height:26em;overflow:auto;font-size:.95em;background:#f7f7f7;padding:.5em .5em .5em 2.8em;margin:.4em 0}\
.events li{padding:.15em 0}.events li.marked{background:#fff3c4}.events a{text-decoration:none}\
.events .t{font-family:monospace;color:#0b5394;white-space:nowrap}.events .robot{font-weight:bold}\
.events .fault_injected .text,.events .mocap_stall_started .text{color:#8a3b00}\
.events .verdict .text{font-weight:bold}\
#events-filter{font-size:1em;padding:.3em;width:min(100%,24em)}\
.log,.command{background:#111;color:#eee;padding:.6em;overflow:auto;white-space:pre-wrap;font-size:.9em}\
.none{color:#777;font-style:italic}";

/// The events filter, and an event's click marking its instant: a line on each errors panel
/// over run time, a ring on the map where the robot was.
const SCRIPT: &str = "(function(){var f=document.getElementById('events-filter');\
if(f){f.addEventListener('input',function(){var q=f.value.toLowerCase();\
document.querySelectorAll('#events li').forEach(function(li){\
li.style.display=li.textContent.toLowerCase().indexOf(q)<0?'none':'';});});}\
var NS='http://www.w3.org/2000/svg';\
function el(svg,id,tag){var e=svg.querySelector('#'+id);if(!e){e=document.createElementNS(NS,tag);e.id=id;svg.appendChild(e);}return e;}\
function mark(t){var ep=document.getElementById('errors-plot');var svg=ep&&ep.querySelector('svg');\
if(svg){var panels=JSON.parse(ep.dataset.panels||'[]');panels.forEach(function(p,k){if(!p.time)return;\
var x=p.px0+(t-p.v0)/(p.v1-p.v0)*(p.px1-p.px0);var l=el(svg,'mark-'+k,'line');\
l.setAttribute('class','instant');l.setAttribute('x1',x);l.setAttribute('x2',x);l.setAttribute('y1',p.py0);l.setAttribute('y2',p.py1);\
l.setAttribute('stroke','#000');l.setAttribute('stroke-width','2');l.setAttribute('stroke-dasharray','6 3');});}\
var rp=document.getElementById('route-plot');var map=rp&&rp.querySelector('svg');\
var path=(rp&&rp.dataset.path||'').split(' ').map(Number);\
if(map&&path.length>=3){var best=0;for(var i=0;i<path.length;i+=3){if(Math.abs(path[i]-t)<Math.abs(path[best]-t))best=i;}\
var fr=rp.dataset.frame.split(' ').map(Number);var c=el(map,'mark-map','circle');c.setAttribute('class','instant');\
c.setAttribute('cx',fr[0]+path[best+1]*fr[2]);c.setAttribute('cy',fr[1]-path[best+2]*fr[2]);c.setAttribute('r','12');\
c.setAttribute('fill','none');c.setAttribute('stroke','#000');c.setAttribute('stroke-width','3');}\
document.body.dataset.marked=t;}\
document.querySelectorAll('#events li').forEach(function(li){li.addEventListener('click',function(){\
document.querySelectorAll('#events li.marked').forEach(function(m){m.classList.remove('marked');});\
li.classList.add('marked');mark(parseFloat(li.dataset.t));});});})();";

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

    #[test]
    fn a_plot_is_never_narrower_than_keeps_its_smallest_text_at_12_5_px() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"1000\" height=\"50\"></svg>";
        assert_eq!(
            plot_svg(svg, 25.0),
            "<svg style=\"min-width:500px\" width=\"1000\" height=\"50\"></svg>"
        );
        assert_eq!(plot_svg("<svg/>", 13.0), "<svg/>", "no width: as it is");
    }
}
