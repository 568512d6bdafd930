//! What the firmware counts on each link: the Robotat client and its mocap
//! samples, the serial link, the waypoint and telemetry links, and the
//! car-following behaviour.

use serde::{Deserialize, Serialize};

/// Counters of the Robotat link and the mocap samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MocapCounters {
    pub connects: u64,
    pub connect_failures: u64,
    pub disconnects: u64,
    pub requests: u64,
    pub replies: u64,
    /// Samples that corrected the estimate.
    pub corrections: u64,
    /// Corrections that left the heading beyond the EKF's heading gate, so
    /// the heading was set to the mocap's (counted in `corrections` too).
    pub heading_resets: u64,
    /// Samples identical to the previous one (skipped).
    pub frozen: u64,
    /// All-zero samples or replies without a body (skipped).
    pub untracked: u64,
    /// Requests with no complete reply within the timeout, or older than the
    /// one a reply answered (the server dropped them).
    pub timeouts: u64,
    /// Replies found to answer the request the previous reply was taken for
    /// (that one answered an older request): the matching caught up.
    #[serde(default)]
    pub rematched: u64,
    /// Requests sent while an earlier one was still awaiting its reply (past
    /// its retry deadline, `robotat_retry_ms`).
    pub retries: u64,
    /// Replies that were not a pose (skipped).
    pub malformed: u64,
    /// Controller steps whose speed was cut because the pose was stale (the
    /// robot had driven more than half of `stale_pose_stop_m` on odometry alone).
    pub stale_pose_slowdowns: u64,
    /// Command ticks at which the robot, stopped by a stale pose, retraced its
    /// steps (a command it had sent since the last correction, negated).
    pub retrace_steps: u64,
}

/// Counters of the serial link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SerialCounters {
    pub commands_sent: u64,
    pub write_errors: u64,
    pub read_errors: u64,
    pub reports: u64,
    pub bad_reports: u64,
    /// Command ticks at which the controller ran without a fresh report.
    pub stale_odometry_steps: u64,
}

/// Counters of the waypoint and telemetry links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LinkCounters {
    pub waypoints: u64,
    pub bad_waypoints: u64,
    pub waypoint_client_drops: u64,
    pub telemetry_sent: u64,
    pub telemetry_errors: u64,
}

/// Counters of the car-following behaviour (`keep_distance_m`; all zero when off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FollowingCounters {
    /// Holds begun for a robot ahead.
    pub holds: u64,
    /// Holds begun at a roundabout entry for a circulating robot.
    pub yields: u64,
    /// Neighbour rows that were not a robot on the platform (the never-tracked
    /// zero pose, off the platform, not finite, not a unit quaternion).
    pub unknown_rows: u64,
    /// Neighbour poses dropped as stale (no usable row for [`crate::following::NEIGHBOUR_STALE_MS`]).
    pub stale_dropped: u64,
}
