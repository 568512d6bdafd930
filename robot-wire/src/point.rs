//! A point on the platform, the unit of a waypoint, and its text form `X,Y`
//! as command lines take it.

use core::fmt;

use crate::math;

/// A point in the mocap frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

impl Point {
    pub fn distance(self, other: Point) -> f64 {
        math::hypot(other.x - self.x, other.y - self.y)
    }
}

/// Why `X,Y` text is not a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointError<'a> {
    /// No comma: the whole text.
    NotAPair(&'a str),
    /// A coordinate that is not a finite number.
    NotANumber(&'a str),
}

impl fmt::Display for PointError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PointError::NotAPair(text) => write!(f, "`{text}` is not X,Y"),
            PointError::NotANumber(text) => write!(f, "`{text}` is not a number"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PointError<'_> {}

/// `X,Y` in metres (spaces around either number allowed); both must be finite.
pub fn parse_point(text: &str) -> Result<Point, PointError<'_>> {
    let (x, y) = text.split_once(',').ok_or(PointError::NotAPair(text))?;
    Ok(Point {
        x: coordinate(x)?,
        y: coordinate(y)?,
    })
}

fn coordinate(text: &str) -> Result<f64, PointError<'_>> {
    let text = text.trim();
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or(PointError::NotANumber(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_validates() {
        assert_eq!(parse_point("-0.45, 1.5"), Ok(Point { x: -0.45, y: 1.5 }));
        assert_eq!(parse_point("1;2"), Err(PointError::NotAPair("1;2")));
        assert_eq!(parse_point("1,inf"), Err(PointError::NotANumber("inf")));
        assert_eq!(parse_point("x,2"), Err(PointError::NotANumber("x")));
        assert_eq!(parse_point("NaN,2"), Err(PointError::NotANumber("NaN")));
    }
}
