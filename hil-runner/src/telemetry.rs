//! The telemetry monitor's decoder: the firmware's UDP datagrams
//! `{"x":…,"y":…,"thetaK":…,"xg":…,"yg":…}` (its own pose estimate and goal).

use serde::{Deserialize, Serialize};

/// One telemetry datagram.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    pub x: f64,
    pub y: f64,
    #[serde(rename = "thetaK")]
    pub theta_k: f64,
    pub xg: f64,
    pub yg: f64,
}

/// Decodes one datagram; `None` for anything that is not telemetry.
pub fn decode(datagram: &[u8]) -> Option<Telemetry> {
    serde_json::from_slice(datagram).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_firmware_telemetry() {
        let t = decode(br#"{"x":0.5,"y":-1,"thetaK":0.1,"xg":0.6,"yg":-1.1}"#).unwrap();
        assert_eq!(t.theta_k, 0.1);
        assert_eq!(t.yg, -1.1);
        assert!(decode(b"{\"x\":1}").is_none());
        assert!(decode(b"\xff").is_none());
    }
}
