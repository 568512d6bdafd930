//! A small virtual-time world for the firmware's tests: a unicycle robot that
//! answers each wheel command with an odometry line (as the 32U4 does by
//! default), a mocap server answering pose requests with the true pose, and a
//! route sender streaming waypoints, all over [`MemoryIo`].

#![allow(dead_code)]

use robotat_firmware::control::{Geometry, Point, Pose, WheelSpeeds};
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::wire::encode_waypoint;
use robotat_firmware::{Firmware, FirmwareConfig};
use std::f64::consts::PI;
use std::time::Duration;

/// A quaternion `[qw, qx, qy, qz]` for a rotation of `yaw` about z.
pub fn yaw_quaternion(yaw: f64) -> [f64; 4] {
    [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()]
}

/// Decodes one 11-byte CBOR float32 wheel command.
pub fn decode_command(bytes: &[u8]) -> WheelSpeeds {
    assert_eq!(bytes.len(), 11, "command length");
    assert_eq!(
        (bytes[0], bytes[1], bytes[6]),
        (0x82, 0xFA, 0xFA),
        "command framing"
    );
    let f = |b: &[u8]| f64::from(f32::from_be_bytes([b[0], b[1], b[2], b[3]]));
    WheelSpeeds {
        left_rpm: f(&bytes[2..6]),
        right_rpm: f(&bytes[7..11]),
    }
}

/// A route: points every `spacing` metres along straights and arcs, given as
/// (length m, curvature 1/m) pieces from `start`.
pub fn route(start: Pose, pieces: &[(f64, f64)], spacing: f64) -> Vec<Point> {
    let step = 0.001;
    let mut pose = start;
    let mut points = vec![Point {
        x: pose.x,
        y: pose.y,
    }];
    let mut since = 0.0;
    for &(length, curvature) in pieces {
        let steps = (length / step).round() as usize;
        for _ in 0..steps {
            pose.theta += curvature * step / 2.0;
            pose.x += step * pose.theta.cos();
            pose.y += step * pose.theta.sin();
            pose.theta += curvature * step / 2.0;
            since += step;
            if since >= spacing - 1e-9 {
                points.push(Point {
                    x: pose.x,
                    y: pose.y,
                });
                since = 0.0;
            }
        }
    }
    points
}

/// An S-shaped route with four 90° curves of the given radius, 10 cm spacing.
pub fn curvy_route(radius: f64) -> Vec<Point> {
    let quarter = PI / 2.0 * radius;
    let k = 1.0 / radius;
    route(
        Pose {
            x: 0.0,
            y: -1.5,
            theta: PI / 2.0,
        },
        &[
            (0.5, 0.0),
            (quarter, k),
            (0.3, 0.0),
            (quarter, -k),
            (0.3, 0.0),
            (quarter, -k),
            (0.3, 0.0),
            (quarter, k),
            (0.5, 0.0),
        ],
        0.1,
    )
}

/// A robot standing on the route's first point, facing along its first segment.
pub fn start_of(route: &[Point]) -> Pose {
    Pose {
        x: route[0].x,
        y: route[0].y,
        theta: (route[1].y - route[0].y).atan2(route[1].x - route[0].x),
    }
}

/// A route from the rig's fixtures (`fixtures/routes/routeN.csv`, `x,y` per line).
pub fn fixture_route(n: u8) -> Vec<Point> {
    let path = format!(
        "{}/../fixtures/routes/route{n}.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (x, y) = l
                .split_once(',')
                .unwrap_or_else(|| panic!("{path}: bad line {l:?}"));
            Point {
                x: x.trim().parse().unwrap(),
                y: y.trim().parse().unwrap(),
            }
        })
        .collect()
}

/// The largest curvature of a route, 1/m (through consecutive point triples).
pub fn tightest_radius(route: &[Point]) -> f64 {
    route
        .windows(3)
        .map(|w| {
            let (a, b, c) = (w[0], w[1], w[2]);
            let cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            a.distance(b) * b.distance(c) * c.distance(a) / (2.0 * cross.abs()).max(1e-12)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the polyline.
pub fn cross_track(route: &[Point], p: Point) -> f64 {
    route
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let len_sq = dx * dx + dy * dy;
            let t = if len_sq > 0.0 {
                (((p.x - a.x) * dx + (p.y - a.y) * dy) / len_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            p.distance(Point {
                x: a.x + t * dx,
                y: a.y + t * dy,
            })
        })
        .fold(f64::INFINITY, f64::min)
}

/// The robot: unicycle kinematics with first-order wheel lag.
pub struct Robot {
    pub pose: Pose,
    pub geometry: Geometry,
    pub wheel_lag_s: f64,
    /// Reported distance = true distance × (1 + slip) (the wrinkled canvas).
    pub slip: f64,
    target: WheelSpeeds,
    wheels: WheelSpeeds,
    /// Motion since the last report.
    drho: f64,
    dtheta: f64,
    /// Dead-reckoned pose since power-on (the 32U4's own frame).
    own: Pose,
}

impl Robot {
    pub fn new(pose: Pose) -> Robot {
        Robot {
            pose,
            geometry: Geometry::default(),
            wheel_lag_s: 0.05,
            slip: 0.0,
            target: WheelSpeeds::default(),
            wheels: WheelSpeeds::default(),
            drho: 0.0,
            dtheta: 0.0,
            own: Pose::default(),
        }
    }

    pub fn command(&mut self, wheels: WheelSpeeds) {
        self.target = wheels;
    }

    pub fn advance(&mut self, dt: f64) {
        let blend = 1.0 - (-dt / self.wheel_lag_s).exp();
        self.wheels.left_rpm += (self.target.left_rpm - self.wheels.left_rpm) * blend;
        self.wheels.right_rpm += (self.target.right_rpm - self.wheels.right_rpm) * blend;
        let twist = self.geometry.twist(self.wheels);
        let ds = twist.v * dt;
        let dth = twist.omega * dt;
        for pose in [&mut self.pose, &mut self.own] {
            let mid = pose.theta + dth / 2.0;
            pose.x += ds * mid.cos();
            pose.y += ds * mid.sin();
            pose.theta += dth;
        }
        self.drho += ds * (1.0 + self.slip);
        self.dtheta += dth;
    }

    /// The report line, resetting the motion since the last one.
    pub fn report(&mut self) -> String {
        let line = format!(
            "{{\"x\":{:.3},\"y\":{:.3},\"theta\":{:.5},\"drho\":{:.6},\"dtheta\":{:.6}}}\n",
            self.own.x * 1000.0,
            self.own.y * 1000.0,
            self.own.theta,
            self.drho,
            self.dtheta
        );
        self.drho = 0.0;
        self.dtheta = 0.0;
        line
    }
}

/// What a run measured.
#[derive(Debug, Clone, Copy)]
pub struct Tracking {
    pub max_m: f64,
    pub mean_m: f64,
    /// Distance from the route's last point when the run ended.
    pub end_distance_m: f64,
}

/// The world around one firmware.
pub struct World {
    pub firmware: Firmware,
    pub io: MemoryIo,
    pub robot: Robot,
    pub now: Duration,
    pub marker_offset_rad: f64,
    /// Where the mocap does not see the robot: (x_min, x_max, y_min, y_max).
    pub dead_zone: Option<[f64; 4]>,
    /// What the server sends for an untracked robot.
    pub untracked: Untracked,
    /// How long a pose reply takes (the pose is sampled when the request arrives).
    pub mocap_latency: Duration,
    /// The last pose sent while tracked (for `Untracked::Freeze`).
    last_tracked: Option<String>,
    /// Bytes scheduled for the firmware: (due, to serial?, bytes).
    pending: Vec<(Duration, Channel, Vec<u8>)>,
}

/// The server's reply for an untracked body (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Untracked {
    Freeze,
    Zeros,
    Silent,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Channel {
    Serial,
    Robotat,
    Waypoints,
}

const TICK: Duration = Duration::from_millis(1);

impl World {
    pub fn new(config: FirmwareConfig, start: Pose) -> World {
        World {
            marker_offset_rad: config.marker_offset_rad,
            firmware: Firmware::new(config),
            io: MemoryIo::new(),
            robot: Robot::new(start),
            now: Duration::ZERO,
            dead_zone: None,
            untracked: Untracked::Freeze,
            mocap_latency: Duration::from_millis(5),
            last_tracked: None,
            pending: Vec::new(),
        }
    }

    /// Sends a waypoint at time `at`.
    pub fn waypoint_at(&mut self, at: Duration, point: Point) {
        self.pending
            .push((at, Channel::Waypoints, encode_waypoint(point).to_vec()));
    }

    /// Runs 1 ms ticks until `until`.
    pub fn run_until(&mut self, until: Duration, mut each_tick: impl FnMut(&World)) {
        while self.now < until {
            self.now += TICK;
            self.robot.advance(TICK.as_secs_f64());
            let now = self.now;
            let mut i = 0;
            while i < self.pending.len() {
                if self.pending[i].0 <= now {
                    let (_, channel, bytes) = self.pending.swap_remove(i);
                    match channel {
                        Channel::Serial => self.io.serial_to_firmware.extend(bytes),
                        Channel::Robotat => self.io.robotat_to_firmware.extend(bytes),
                        Channel::Waypoints => self.io.waypoints_to_firmware.extend(bytes),
                    }
                } else {
                    i += 1;
                }
            }
            self.firmware.poll(now, &mut self.io);
            for command in self.io.take_serial().chunks(11) {
                self.robot.command(decode_command(command));
                let line = self.robot.report();
                self.pending.push((
                    now + Duration::from_millis(10),
                    Channel::Serial,
                    line.into_bytes(),
                ));
            }
            if !self.io.take_robotat().is_empty() && self.io.robotat_connected {
                if let Some(reply) = self.mocap_reply() {
                    self.pending.push((
                        now + self.mocap_latency,
                        Channel::Robotat,
                        reply.into_bytes(),
                    ));
                }
            }
            self.io.take_telemetry();
            each_tick(self);
        }
    }

    fn mocap_reply(&mut self) -> Option<String> {
        let p = self.robot.pose;
        let hidden = self
            .dead_zone
            .is_some_and(|[x0, x1, y0, y1]| (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y));
        if hidden {
            return match self.untracked {
                Untracked::Freeze => self.last_tracked.clone(),
                Untracked::Zeros => Some("[0,0,0,0,0,0,0]".to_string()),
                Untracked::Silent => None,
            };
        }
        let [qw, qx, qy, qz] = yaw_quaternion(p.theta + self.marker_offset_rad);
        let reply = format!(
            "[{:.4},{:.4},0.04,{qw:.6},{qx:.6},{qy:.6},{qz:.6}]",
            p.x, p.y
        );
        self.last_tracked = Some(reply.clone());
        Some(reply)
    }

    /// Streams `route` as the lab's route sender does (one point every
    /// spacing / speed) from `start_at`, runs until the robot is done, and
    /// measures the cross-track error of the true pose from `start_at` on.
    pub fn follow(&mut self, route: &[Point], speed: f64, start_at: Duration) -> Tracking {
        let period = Duration::from_secs_f64(0.1 / speed);
        for (i, &p) in route.iter().enumerate() {
            self.waypoint_at(start_at + period * i as u32, p);
        }
        let last_sent = start_at + period * (route.len() as u32 - 1);
        let end = last_sent + Duration::from_secs(4);
        let last = *route.last().expect("route has points");
        let (mut max, mut sum, mut count) = (0.0f64, 0.0, 0u32);
        let mut samples = 0u32;
        let mut arrived = false;
        self.run_until(end, |world| {
            samples += 1;
            let here = Point {
                x: world.robot.pose.x,
                y: world.robot.pose.y,
            };
            arrived |= world.now >= last_sent && here.distance(last) < 0.15;
            if world.now >= start_at && !arrived && samples % 10 == 0 {
                let e = cross_track(route, here);
                max = max.max(e);
                sum += e;
                count += 1;
            }
        });
        Tracking {
            max_m: max,
            mean_m: sum / f64::from(count.max(1)),
            end_distance_m: last.distance(Point {
                x: self.robot.pose.x,
                y: self.robot.pose.y,
            }),
        }
    }
}
