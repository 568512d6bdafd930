//! Facts about the built-in Guatemala track and its validation routes, and
//! the behaviour of planning, route measures, lane checks and the SVG map.

use std::collections::VecDeque;
use std::path::Path;

use proptest::prelude::*;
use track::design::{self, ROUTE_ENDS, ROUTE_SPACING_M};
use track::geometry::{circumradius, polygon_contains};
use track::{LaneKind, MapSvg, PathStyle, PlanError, Point, Route, Track};

fn fixtures() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

#[test]
fn track_fixture_equals_the_generator_output() {
    let file = std::fs::read_to_string(fixtures().join("track/guatemala.json")).unwrap();
    let generated = design::guatemala().to_json();
    assert!(
        file == generated,
        "fixtures/track/guatemala.json is stale: run `cargo run -p track --example regenerate`"
    );
    assert_eq!(Track::builtin(), design::guatemala());
}

#[test]
fn route_fixtures_equal_the_replanned_routes() {
    let track = Track::builtin();
    for (n, route) in design::validation_routes(&track)
        .unwrap()
        .iter()
        .enumerate()
    {
        let path = fixtures().join(format!("routes/route{}.csv", n + 1));
        let file = std::fs::read_to_string(&path).unwrap();
        assert!(file == route.to_csv(), "{} is stale", path.display());
        assert_eq!(Route::builtin(n as u8 + 1).as_ref(), Some(route));
        assert_eq!(&Route::load_csv(&path).unwrap(), route);
    }
    assert!(Route::builtin(0).is_none() && Route::builtin(4).is_none());
}

/// Lanes reachable from lane 0 following `edges`.
fn reachable(edges: &[Vec<usize>]) -> Vec<bool> {
    let mut seen = vec![false; edges.len()];
    let mut queue = VecDeque::from([0]);
    seen[0] = true;
    while let Some(l) = queue.pop_front() {
        for &n in &edges[l] {
            if !seen[n] {
                seen[n] = true;
                queue.push_back(n);
            }
        }
    }
    seen
}

#[test]
fn lane_graph_is_strongly_connected() {
    let track = Track::builtin();
    let forward: Vec<Vec<usize>> = track.lanes.iter().map(|l| l.next.clone()).collect();
    let backward = track.predecessors();
    let unreached: Vec<usize> = reachable(&forward)
        .iter()
        .zip(reachable(&backward))
        .enumerate()
        .filter(|(_, (f, b))| !(**f && *b))
        .map(|(i, _)| i)
        .collect();
    assert!(
        unreached.is_empty(),
        "lanes not strongly connected with lane 0: {unreached:?}"
    );
    assert!(track.lanes.len() > 100);
}

#[test]
fn road_and_lane_dimensions_follow_the_spec() {
    let track = Track::builtin();
    for road in &track.roads {
        let w = road.width_m;
        let known = [0.249, 0.440, 0.631];
        assert!(
            known.iter().any(|k| (w - k).abs() < 1e-9),
            "{} is {w} m wide",
            road.name
        );
    }
    for lane in track.lanes.iter().filter(|l| l.kind == LaneKind::Road) {
        assert!((lane.width_m - 0.183).abs() < 1e-9 || (lane.width_m - 0.374).abs() < 1e-9);
    }
    let names: Vec<&str> = track.zones.iter().map(|z| z.id.as_str()).collect();
    assert_eq!(names, ["reforma", "obelisco", "muxbal", "zona1"]);
    let reforma_3_lane = track
        .roads
        .iter()
        .filter(|r| (r.width_m - 0.631).abs() < 1e-9)
        .count();
    assert_eq!(
        reforma_3_lane, 4,
        "three lanes each way on both parts of Reforma"
    );
}

/// Radius of a lane or road centre line at sample `i` (over neighbours
/// ~10 cm away).
fn local_radii(points: &[Point]) -> Vec<f64> {
    let route = Route {
        points: track::geometry::resample(points, 0.02),
    };
    let p = &route.points;
    (5..p.len().saturating_sub(5))
        .map(|i| circumradius(p[i - 5], p[i], p[i + 5]))
        .collect()
}

/// Number of separate stretches where the radius is at most `limit`.
fn curves_tighter_than(radii: &[f64], limit: f64) -> usize {
    let mut count = 0;
    let mut inside = false;
    for &r in radii {
        if r <= limit && !inside {
            count += 1;
        }
        inside = r <= limit;
    }
    count
}

#[test]
fn roundabout_lanes_have_radii_of_at_most_0_6_m() {
    let track = Track::builtin();
    let ring = track
        .roads
        .iter()
        .position(|r| r.name == "Obelisco roundabout")
        .unwrap();
    let ring_lanes: Vec<_> = track
        .lanes
        .iter()
        .filter(|l| l.kind == LaneKind::Road && l.on == ring)
        .collect();
    assert!(
        ring_lanes.len() >= 16,
        "two lanes, split at eight entries and exits"
    );
    for lane in ring_lanes.into_iter().filter(|l| l.centre.len() >= 3) {
        let p = &lane.centre;
        let r = circumradius(p[0], p[p.len() / 2], p[p.len() - 1]);
        assert!(r <= 0.6 && r > 0.2, "ring lane radius {r}");
    }
}

#[test]
fn muxbal_has_at_least_three_curves_of_radius_at_most_0_35_m() {
    let track = Track::builtin();
    let muxbal = track
        .roads
        .iter()
        .find(|r| r.name == "Carretera a Muxbal")
        .unwrap();
    let radii = local_radii(&muxbal.centre);
    assert!(curves_tighter_than(&radii, 0.35) >= 3);
    // Both of its lanes too (every hairpin is tight in either direction).
    let id = track
        .roads
        .iter()
        .position(|r| r.name == "Carretera a Muxbal")
        .unwrap();
    for lane in track
        .lanes
        .iter()
        .filter(|l| l.kind == LaneKind::Road && l.on == id)
    {
        assert!(curves_tighter_than(&local_radii(&lane.centre), 0.35) >= 3);
    }
    let route2 = Route::builtin(2).unwrap();
    let on_route = curves_tighter_than(&local_radii(&route2.points), 0.35);
    assert!(
        on_route >= 3,
        "route 2 has {on_route} curves of radius ≤ 0.35 m"
    );
}

#[test]
fn validation_routes_are_long_smooth_and_tracked() {
    let track = Track::builtin();
    for n in 1..=3u8 {
        let route = Route::builtin(n).unwrap();
        let len = route.length();
        assert!((6.0..=15.0).contains(&len), "route {n} is {len} m");
        let p = &route.points;
        for w in p.windows(2).take(p.len() - 2) {
            // Chords of 10 cm arcs: a little shorter on the tightest curves.
            let d = w[0].distance(w[1]);
            assert!(
                (ROUTE_SPACING_M - 5e-3..=ROUTE_SPACING_M + 1e-3).contains(&d),
                "route {n} spacing {d}"
            );
        }
        for q in p {
            assert!(
                q.y.abs() <= 1.85,
                "route {n} leaves the tracked band at {q:?}"
            );
            let to_corner = Point::new(1.9 - q.x.abs(), 2.4 - q.y.abs()).norm();
            assert!(to_corner >= 0.7, "route {n} comes near a corner at {q:?}");
            assert!(
                !track.lane_departure(*q),
                "route {n} point {q:?} is off the lanes"
            );
        }
        let (from, to) = ROUTE_ENDS[usize::from(n - 1)];
        assert!(p[0].distance(from) < 0.01 && p[p.len() - 1].distance(to) < 0.01);
        // No kink sharper than the lane geometry (right turns of ~0.12 m).
        let (r, at) = route.tightest_radius();
        assert!(r >= 0.12, "route {n} has a {r} m kink at {at:?}");
    }
}

fn passes_junction(track: &Track, route: &Route, name: &str) -> bool {
    let j = track.junctions.iter().find(|j| j.name == name).unwrap();
    route.points.iter().any(|p| polygon_contains(&j.area, *p))
}

fn uses_road(track: &Track, route: &Route, name: &str) -> bool {
    route.points.iter().any(|p| {
        track.snap(*p).is_some_and(|pos| {
            let lane = &track.lanes[pos.lane];
            lane.kind == LaneKind::Road && track.roads[lane.on].name == name
        })
    })
}

#[test]
fn routes_visit_what_the_spec_says() {
    let track = Track::builtin();
    let r1 = Route::builtin(1).unwrap();
    assert!(uses_road(&track, &r1, "Obelisco roundabout"));
    assert!(passes_junction(&track, &r1, "4-way intersection"));
    assert!(
        uses_road(&track, &r1, "Obelisco south avenue")
            && uses_road(&track, &r1, "Obelisco east avenue")
    );
    let r2 = Route::builtin(2).unwrap();
    assert!(uses_road(&track, &r2, "Carretera a Muxbal"));
    assert_eq!(
        track.zone_at(r2.points[r2.points.len() - 1]).unwrap().id,
        "muxbal"
    );
    let r3 = Route::builtin(3).unwrap();
    assert!(uses_road(&track, &r3, "Reforma auxiliary lane westbound"));
    let reforma = &track.zones.iter().find(|z| z.id == "reforma").unwrap().area;
    let inside: Vec<bool> = r3.points.iter().map(|p| reforma.contains(*p)).collect();
    let entered = inside.iter().position(|&b| b).unwrap();
    let left = entered + inside[entered..].iter().position(|&b| !b).unwrap();
    assert!(
        inside[left..].iter().all(|&b| !b),
        "route 3 returns to Reforma"
    );
    let ys: Vec<f64> = r3.points[entered..left].iter().map(|p| p.y).collect();
    let span =
        ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 2.0, "route 3 crosses all of Reforma ({span} m)");
}

#[test]
fn planning_reports_off_track_and_unreachable_points() {
    let track = Track::builtin();
    let green = Point::new(1.42, -0.81); // inside the first Muxbal hairpin
    assert!(track.lane_departure(green));
    let on = ROUTE_ENDS[0].0;
    assert!(matches!(
        track.plan_route(green, on, 0.1),
        Err(PlanError::OffTrack { which: "start", .. })
    ));
    assert!(matches!(
        track.plan_route(on, Point::new(5.0, 0.0), 0.1),
        Err(PlanError::OffTrack { which: "end", .. })
    ));
    assert_eq!(
        track.plan_route(on, on, 0.0),
        Err(PlanError::BadSpacing(0.0))
    );
    let msg = track.plan_route(green, on, 0.1).unwrap_err().to_string();
    assert!(msg.contains("off the track"), "{msg}");

    // Two lanes with no connection between them.
    let mut island = track.clone();
    island.lanes.truncate(2);
    for l in &mut island.lanes {
        l.next.clear();
    }
    let a = island.lanes[0].centre[1];
    let b = island.lanes[1].centre[1];
    assert!(matches!(
        island.plan_route(a, b, 0.1),
        Err(PlanError::Unreachable { .. })
    ));
}

#[test]
fn a_route_behind_the_start_on_the_same_lane_goes_round() {
    let track = Track::builtin();
    let lane = track
        .lanes
        .iter()
        .find(|l| l.kind == LaneKind::Road && l.length() > 0.5)
        .unwrap();
    let ahead = track
        .plan_route(lane.centre[0], *lane.centre.last().unwrap(), 0.1)
        .unwrap();
    assert!((ahead.length() - lane.length()).abs() < 0.02);
    let back = track
        .plan_route(*lane.centre.last().unwrap(), lane.centre[0], 0.1)
        .unwrap();
    assert!(back.length() > 1.0, "a loop back to the lane's start");
}

#[test]
fn lane_departure_knows_lanes_junctions_and_green() {
    let track = Track::builtin();
    let lane = &track.lanes[0];
    let mid = lane.centre[lane.centre.len() / 2];
    assert!(!track.lane_departure(mid));
    // Inside the 4-way box, away from every connection's centre line.
    let four = track
        .junctions
        .iter()
        .find(|j| j.name == "4-way intersection")
        .unwrap();
    let c = four.area[0].plus(four.area[2]).scale(0.5);
    assert!(!track.lane_departure(c.plus(Point::new(0.2, 0.2))));
    // Reforma's median, the Obelisco's island, outside the platform.
    assert!(track.lane_departure(Point::new(-1.1, 0.794)));
    assert!(track.lane_departure(Point::new(-0.55, -1.06)));
    assert!(track.lane_departure(Point::new(0.0, 3.0)));
}

#[test]
fn cross_track_error_on_known_geometry() {
    let route = Route {
        points: vec![
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
        ],
    };
    assert!((route.cross_track_error(Point::new(0.5, 0.3)) - 0.3).abs() < 1e-12);
    assert!((route.cross_track_error(Point::new(1.2, 0.5)) - 0.2).abs() < 1e-12);
    assert!((route.cross_track_error(Point::new(-0.3, -0.4)) - 0.5).abs() < 1e-12);
    assert_eq!(route.cross_track_error(Point::new(1.0, 0.7)), 0.0);
    assert!((route.length() - 2.0).abs() < 1e-12);
}

#[test]
fn csv_errors_name_the_line() {
    let err = Route::parse_csv("x,y\n0,0\n1,zz\n", "r.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("r.csv") && err.contains("line 3") && err.contains("zz"),
        "{err}"
    );
    let err = Route::parse_csv("a,b\n0,0\n", "r.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("header"), "{err}");
    let err = Route::parse_csv("x,y\n0,0\n", "r.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("at least two"), "{err}");
    let err = Route::load_csv(Path::new("/nonexistent/r.csv"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn bad_track_files_get_clear_errors() {
    let err = Track::load(Path::new("/nonexistent/t.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("cannot read"), "{err}");
    let err = Track::parse("{\"name\": 3}", "t.json")
        .unwrap_err()
        .to_string();
    assert!(err.contains("t.json"), "{err}");
    let mut t = Track::builtin();
    t.lanes[0].next.push(999_999);
    let text = serde_json::to_string(&t).unwrap();
    let err = Track::parse(&text, "t.json").unwrap_err().to_string();
    assert!(err.contains("missing lane 999999"), "{err}");
}

/// Checks that every tag opened is closed in order (a small XML
/// well-formedness check: tags, attributes quoted, no stray `<` or `&`).
fn check_well_formed(svg: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        let text = &rest[..open];
        if text.contains('>') {
            return Err(format!("stray > in {text:?}"));
        }
        for (i, _) in text.match_indices('&') {
            let ent = &text[i..];
            if !["&amp;", "&lt;", "&gt;", "&quot;", "&#"]
                .iter()
                .any(|e| ent.starts_with(e))
            {
                return Err("bare &".into());
            }
        }
        let close = rest[open..].find('>').ok_or("unclosed tag")? + open;
        let tag = &rest[open + 1..close];
        if tag.contains('<') {
            return Err(format!("< inside tag {tag:?}"));
        }
        if tag.matches('"').count() % 2 != 0 {
            return Err(format!("unbalanced quotes in {tag:?}"));
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop().ok_or("close without open")?;
            if top != name.trim() {
                return Err(format!("</{name}> closes <{top}>"));
            }
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().ok_or("empty tag")?;
            stack.push(name.to_string());
        }
        rest = &rest[close + 1..];
    }
    if stack.is_empty() {
        Ok(())
    } else {
        Err(format!("unclosed {stack:?}"))
    }
}

#[test]
fn map_svg_is_well_formed_and_has_everything() {
    let track = Track::builtin();
    let route = Route::builtin(1).unwrap();
    let svg = MapSvg::new(&track)
        .shade_cells(&[(-1.8, 2.3, 0.1), (1.8, -2.3, 0.1)], "mocap dead zone")
        .polyline(&route.points, PathStyle::planned(), "planned <route 1>")
        .polyline(
            &route.points[..10],
            PathStyle::executed(),
            "executed & measured",
        )
        .finish();
    check_well_formed(&svg).unwrap();
    assert!(svg.starts_with("<svg"));
    for text in [
        "Avenida Reforma",
        "Obelisco",
        "Carretera a Muxbal",
        "Zona 1",
        "mocap dead zone",
        "planned &lt;route 1&gt;",
        "executed &amp; measured",
        "stroke-dasharray",
    ] {
        assert!(svg.contains(text), "map lacks {text}");
    }
    assert!(check_well_formed("<svg><g></svg>").is_err());
}

proptest! {
    #[test]
    fn csv_round_trips(points in prop::collection::vec((-1.9f64..1.9, -2.4f64..2.4), 2..40)) {
        let route = Route { points: points.iter().map(|&(x, y)| Point::new(x, y).rounded()).collect() };
        let csv = route.to_csv();
        let back = Route::parse_csv(&csv, "mem").unwrap();
        prop_assert_eq!(&back, &route);
        prop_assert_eq!(back.to_csv(), csv);
    }

    #[test]
    fn tightest_radius_of_a_sampled_circle(r in 0.1f64..1.0, spacing in 0.02f64..0.1) {
        // Most of a circle, sampled every `spacing` of arc.
        let n = ((1.9 * std::f64::consts::PI * r) / spacing) as usize;
        let points: Vec<Point> = (0..=n)
            .map(|i| Point::new(r * (i as f64 * spacing / r).cos(), r * (i as f64 * spacing / r).sin()).rounded())
            .collect();
        let route = Route { points };
        let (found, _) = route.tightest_radius();
        prop_assert!((found - r).abs() < 0.03 * r + 0.002, "radius {} for {}", found, r);
    }

    #[test]
    fn planned_routes_stay_on_the_lanes(a in 0usize..10_000, b in 0usize..10_000) {
        let track = Track::builtin();
        let roads: Vec<_> = track.lanes.iter().filter(|l| l.kind == LaneKind::Road).collect();
        let la = roads[a % roads.len()];
        let lb = roads[b % roads.len()];
        let from = la.centre[la.centre.len() / 2];
        let to = lb.centre[lb.centre.len() / 2];
        let route = track.plan_route(from, to, 0.1).unwrap();
        prop_assert!(route.points[0].distance(from) < 1e-3);
        prop_assert!(route.points[route.points.len() - 1].distance(to) < 1e-3);
        for p in &route.points {
            prop_assert!(!track.lane_departure(*p));
        }
    }

    #[test]
    fn lane_departure_matches_a_scan_of_every_lane(x in -1.95f64..1.95, y in -2.45f64..2.45) {
        let track = Track::builtin();
        let p = Point::new(x, y);
        let in_lane = track.lanes.iter().any(|l| {
            track::geometry::project(&l.centre, p).is_some_and(|pr| pr.distance <= l.width_m / 2.0)
        });
        let in_junction = track.junctions.iter().any(|j| polygon_contains(&j.area, p));
        prop_assert_eq!(track.lane_departure(p), !(in_lane || in_junction));
    }
}
