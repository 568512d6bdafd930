//! The control loop does not touch the heap: after start-up, polling the
//! firmware through reports, pose replies, waypoints, timeouts and telemetry
//! makes no allocation. Alone in its binary: the allocator counts only on the
//! test's own thread.

use robot_wire::encode_waypoint;
use robotat_firmware::control::Point;
use robotat_firmware::{
    ControllerKind, Firmware, FirmwareConfig, RobotatLink, SerialLink, TelemetryLink, WaypointLink,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io;
use std::time::Duration;

struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Links on fixed buffers: one pending input per link, outputs only counted.
struct FixedIo {
    serial_in: [u8; 128],
    serial_in_len: usize,
    robotat_in: [u8; 128],
    robotat_in_len: usize,
    waypoint_in: [u8; 8],
    waypoint_in_len: usize,
    requests: u32,
    commands: u32,
    datagrams: u32,
}

fn take(src: &mut [u8], len: &mut usize, buf: &mut [u8]) -> usize {
    let n = (*len).min(buf.len());
    buf[..n].copy_from_slice(&src[..n]);
    src.copy_within(n..*len, 0);
    *len -= n;
    n
}

impl SerialLink for FixedIo {
    fn serial_write(&mut self, _: &[u8]) -> io::Result<()> {
        self.commands += 1;
        Ok(())
    }
    fn serial_read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        Ok(take(&mut self.serial_in, &mut self.serial_in_len, buf))
    }
}

impl RobotatLink for FixedIo {
    fn robotat_connect(&mut self) -> io::Result<()> {
        Ok(())
    }
    fn robotat_send(&mut self, _: &[u8]) -> io::Result<()> {
        self.requests += 1;
        Ok(())
    }
    fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        Ok(take(&mut self.robotat_in, &mut self.robotat_in_len, buf))
    }
    fn robotat_disconnect(&mut self) {}
}

impl WaypointLink for FixedIo {
    fn waypoint_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        Ok(take(&mut self.waypoint_in, &mut self.waypoint_in_len, buf))
    }
}

impl TelemetryLink for FixedIo {
    fn telemetry_send(&mut self, _: &[u8]) -> io::Result<()> {
        self.datagrams += 1;
        Ok(())
    }
}

fn put(dst: &mut [u8], len: &mut usize, bytes: &[u8]) {
    dst[*len..*len + bytes.len()].copy_from_slice(bytes);
    *len += bytes.len();
}

#[test]
fn polling_does_not_allocate() {
    // The counter sees an allocation on this thread.
    COUNTING.with(|c| c.set(true));
    drop(std::hint::black_box(vec![1u8; 16]));
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get), 1);
    ALLOCATIONS.with(|n| n.set(0));
    // car-following on: the list request, two-row replies, a neighbour ahead
    let runs = [
        (ControllerKind::Pid, 0.0),
        (ControllerKind::Lookahead, 0.0),
        (ControllerKind::Pid, 0.2),
        (ControllerKind::Lookahead, 0.2),
    ];
    for (controller, keep_distance_m) in runs {
        let mut firmware = Firmware::new(FirmwareConfig {
            controller,
            keep_distance_m,
            neighbours: vec![3],
            ..FirmwareConfig::default()
        });
        let mut io = FixedIo {
            serial_in: [0; 128],
            serial_in_len: 0,
            robotat_in: [0; 128],
            robotat_in_len: 0,
            waypoint_in: [0; 8],
            waypoint_in_len: 0,
            requests: 0,
            commands: 0,
            datagrams: 0,
        };
        let report = br#"{"x":1.000,"y":0.000,"theta":0.0000,"drho":0.0100,"dtheta":0.0010}
"#;
        let replies: [&[u8]; 4] = if keep_distance_m > 0.0 {
            [
                b"[0.1000,0.2000,0.04,0.0292,0,0,0.9996,0.3,0.2,0.04,1,0,0,0]",
                br#"{"data":[0.1100,0.2000,0.04,0.0292,0,0,0.9996,0.3,0.2,0.04,1,0,0,0]}"#,
                b"[0,0,0,0,0,0,0,0,0,0,0,0,0,0]",
                b"garbage",
            ]
        } else {
            [
                b"[0.1000,0.2000,0.04,0.0292,0,0,0.9996]",
                br#"{"data":[0.1100,0.2000,0.04,0.0292,0,0,0.9996]}"#,
                b"[0,0,0,0,0,0,0]",
                b"garbage",
            ]
        };
        let mut requests_seen = 0;
        COUNTING.with(|c| c.set(true));
        for t in 0..20_000u64 {
            if t % 100 == 10 {
                put(&mut io.serial_in, &mut io.serial_in_len, report);
            }
            if t % 142 == 0 {
                let waypoint = encode_waypoint(Point {
                    x: t as f64 * 1e-4,
                    y: 0.5,
                });
                put(&mut io.waypoint_in, &mut io.waypoint_in_len, &waypoint);
            }
            // Answer three requests in four; the fourth times out.
            if io.requests > requests_seen {
                requests_seen = io.requests;
                let reply = replies[requests_seen as usize % 4];
                if requests_seen % 4 != 3 {
                    put(&mut io.robotat_in, &mut io.robotat_in_len, reply);
                }
            }
            firmware.poll(Duration::from_millis(t), &mut io);
        }
        COUNTING.with(|c| c.set(false));
        let allocations = ALLOCATIONS.with(Cell::get);
        assert_eq!(
            allocations, 0,
            "{controller:?}: {allocations} allocations in the loop"
        );
        let state = firmware.state();
        assert!(
            io.commands >= 199 && io.datagrams >= 199 && state.mocap.corrections > 10,
            "{state:?}"
        );
        assert!(
            state.mocap.timeouts > 0 && state.links.waypoints > 100,
            "{state:?}"
        );
        assert_eq!(
            state.following.unknown_rows > 0,
            keep_distance_m > 0.0,
            "the zero rows of the neighbour: {state:?}"
        );
    }
}
