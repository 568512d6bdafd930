//! Fewer points to draw, the same picture: a route or a path of a million points drawn as
//! at most [`MAX_DRAWN`] per line, so `route.svg`, `errors.svg` and `report.html` stay a few
//! hundred kilobytes whatever the run. The trace (`trace.jsonl`) keeps every sample; only
//! the drawing is thinned. A line with no more than [`MAX_DRAWN`] points is drawn as it is.

use track::Point;

/// The most points one drawn line (a polyline of `route.svg`, a series of `errors.svg`) gets.
pub const MAX_DRAWN: usize = 4000;

/// `points` thinned to at most `max` (at least 2) that keep the line's shape: a point is
/// kept when it is at least the line's length / `max` from the last kept one (so a robot
/// standing still or a route sampled every 0.1 mm become a few points, while corners stay),
/// the first and the last always; if that still leaves too many (a line that doubles back
/// on itself), every k-th of them.
pub fn path(points: &[Point], max: usize) -> Vec<Point> {
    let max = max.max(2);
    if points.len() <= max {
        return points.to_vec();
    }
    let length: f64 = points
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum();
    let step = length / max as f64;
    let mut kept = vec![points[0]];
    for p in &points[1..points.len() - 1] {
        let last = kept[kept.len() - 1];
        if (p.x - last.x).hypot(p.y - last.y) >= step {
            kept.push(*p);
        }
    }
    kept.push(points[points.len() - 1]);
    every_kth(kept, max)
}

/// A time series thinned to at most `max` points (at least 4), keeping its peaks: the
/// samples fall into `max` / 2 buckets by index, and each bucket keeps its lowest and
/// highest value, in time order; the first and the last sample are kept.
pub fn series(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let max = max.max(4);
    if points.len() <= max {
        return points;
    }
    let buckets = (max - 2) / 2;
    let inner = &points[1..points.len() - 1];
    let mut kept = vec![points[0]];
    for b in 0..buckets {
        let bucket = &inner[b * inner.len() / buckets..(b + 1) * inner.len() / buckets];
        let by_value = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(lo), Some(hi)) = (
            bucket
                .iter()
                .enumerate()
                .min_by(|a, b| by_value(&a.1, &b.1)),
            bucket
                .iter()
                .enumerate()
                .max_by(|a, b| by_value(&a.1, &b.1)),
        ) else {
            continue;
        };
        let (first, second) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        kept.push(*first.1);
        if second.0 != first.0 {
            kept.push(*second.1);
        }
    }
    kept.push(points[points.len() - 1]);
    kept
}

/// Every k-th point of `points` (the last always), at most `max` of them.
fn every_kth(points: Vec<Point>, max: usize) -> Vec<Point> {
    if points.len() <= max {
        return points;
    }
    let k = points.len().div_ceil(max - 1);
    let last = points[points.len() - 1];
    let mut kept: Vec<Point> = points.into_iter().step_by(k).collect();
    kept.push(last);
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point { x, y }
    }

    /// The largest distance from a point of `line` to the nearest point of `kept`.
    fn farthest(line: &[Point], kept: &[Point]) -> f64 {
        line.iter()
            .map(|a| {
                kept.iter()
                    .map(|b| (a.x - b.x).hypot(a.y - b.y))
                    .fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_short_line_is_drawn_as_it_is() {
        let line: Vec<Point> = (0..10).map(|i| p(i as f64, 0.0)).collect();
        assert_eq!(path(&line, 10), line);
        let s: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 1.0)).collect();
        assert_eq!(series(s.clone(), 10), s);
    }

    #[test]
    fn a_million_point_route_keeps_its_shape_in_a_bounded_number_of_points() {
        // a square's outline, 10⁶ points 0.016 mm apart
        let n = 1_000_000;
        let line: Vec<Point> = (0..n)
            .map(|i| {
                let s = 4.0 * i as f64 / n as f64;
                match s as usize {
                    0 => p(s, 0.0),
                    1 => p(1.0, s - 1.0),
                    2 => p(3.0 - s, 1.0),
                    _ => p(0.0, 4.0 - s),
                }
            })
            .collect();
        let kept = path(&line, MAX_DRAWN);
        assert!(kept.len() <= MAX_DRAWN, "{}", kept.len());
        assert!(kept.len() > MAX_DRAWN / 2, "{}", kept.len());
        assert_eq!((kept[0], kept[kept.len() - 1]), (line[0], line[n - 1]));
        // every point of the route is within one step (4 m / 4000 = 1 mm) of a kept one
        let sample: Vec<Point> = line.iter().step_by(97).copied().collect();
        assert!(
            farthest(&sample, &kept) <= 0.0011,
            "{}",
            farthest(&sample, &kept)
        );
        // the corners are there
        for corner in [p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)] {
            assert!(farthest(&[corner], &kept) < 0.0011, "{corner:?}");
        }
    }

    #[test]
    fn a_line_that_doubles_back_is_still_bounded() {
        // back and forth along one metre, 100 000 times: every point far from the last kept
        let line: Vec<Point> = (0..200_000).map(|i| p((i % 2) as f64, 0.0)).collect();
        let kept = path(&line, 100);
        assert!(kept.len() <= 100, "{}", kept.len());
        assert_eq!(kept[kept.len() - 1], line[line.len() - 1]);
    }

    #[test]
    fn a_thinned_series_keeps_its_peaks_in_time_order() {
        let mut s: Vec<(f64, f64)> = (0..100_000).map(|i| (i as f64 * 0.01, 0.0)).collect();
        s[31_415].1 = 2.5;
        s[77_777].1 = -1.5;
        let kept = series(s.clone(), 1000);
        assert!(kept.len() <= 1000, "{}", kept.len());
        assert!(kept.contains(&s[31_415]) && kept.contains(&s[77_777]));
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0), "in time order");
        assert_eq!((kept[0], kept[kept.len() - 1]), (s[0], s[99_999]));
    }
}
