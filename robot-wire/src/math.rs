//! The float functions `core` lacks: the platform's (std) or libm's (no_std).

#[cfg(feature = "std")]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

#[cfg(not(feature = "std"))]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

#[cfg(feature = "std")]
pub(crate) fn round(v: f64) -> f64 {
    v.round()
}

#[cfg(not(feature = "std"))]
pub(crate) fn round(v: f64) -> f64 {
    libm::round(v)
}

#[cfg(feature = "std")]
pub(crate) fn abs(v: f64) -> f64 {
    v.abs()
}

#[cfg(not(feature = "std"))]
pub(crate) fn abs(v: f64) -> f64 {
    libm::fabs(v)
}

#[cfg(feature = "std")]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    x.hypot(y)
}

#[cfg(not(feature = "std"))]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}
