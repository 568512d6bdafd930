//! Benchmarks of the calls the runner makes: planning a validation route,
//! the per-step lane-departure check and the cross-track error.
//!
//! `cargo bench -p track`

use criterion::{criterion_group, criterion_main, Criterion};
use track::design::{ROUTE_ENDS, ROUTE_SPACING_M};
use track::{Point, Route, Track};

fn benches(c: &mut Criterion) {
    let track = Track::builtin();
    let (from, to) = ROUTE_ENDS[0];
    c.bench_function("plan_route route 1", |b| {
        b.iter(|| track.plan_route(from, to, ROUTE_SPACING_M).unwrap())
    });
    let p = Point::new(0.3, -0.5);
    c.bench_function("lane_departure", |b| {
        b.iter(|| track.lane_departure(std::hint::black_box(p)))
    });
    let route = Route::builtin(2).unwrap();
    c.bench_function("cross_track_error route 2", |b| {
        b.iter(|| route.cross_track_error(std::hint::black_box(p)))
    });
    c.bench_function("Track::builtin", |b| b.iter(Track::builtin));
}

criterion_group!(group, benches);
criterion_main!(group);
