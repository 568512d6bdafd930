//! One CPU for a virtual-clock loop and its ESP-IDF apps: the rig and an app take turns and
//! never run at once, and a hand-over between two processes on one CPU is a switch on that
//! CPU's run queue, where across CPUs it is a wake-up of the other CPU (on a virtual machine, of
//! another virtual CPU through the hypervisor) — measured on this 2-core machine, route 1 of the
//! example app took 11 ms of loop pinned against 22 ms unpinned (hil-runner README, "Virtual
//! clock"). [`pin_loop_thread`] pins the calling thread, before it starts its apps (they inherit
//! its CPU), to the CPU of the allowed set that the fewest of this process's pinned loops use
//! (so the runs of `search --jobs 2` spread over the cores); the returned [`LoopPin`] gives the
//! thread its CPUs back when the last pin on it is dropped.

use std::cell::RefCell;
use std::sync::Mutex;

/// Loops pinned per CPU, this process's.
static PINNED: Mutex<Vec<usize>> = Mutex::new(Vec::new());

thread_local! {
    /// The calling thread's pin: its CPU, its CPUs before, and how many [`LoopPin`]s hold it.
    static PIN: RefCell<Option<(usize, libc::cpu_set_t, usize)>> = const { RefCell::new(None) };
}

/// The calling thread's pin to one CPU; dropping the last one restores its CPUs (on the
/// thread that pinned: it is not `Send`).
pub struct LoopPin(std::marker::PhantomData<*const ()>);

/// Pins the calling thread to one CPU of those it may use (already pinned: the same CPU). Where
/// the CPUs cannot be read or set the thread is left as it is.
pub fn pin_loop_thread() -> LoopPin {
    PIN.with(|pin| {
        let mut pin = pin.borrow_mut();
        if let Some((_, _, holders)) = pin.as_mut() {
            *holders += 1;
            return;
        }
        // SAFETY: cpu_set_t is plain data; the calls write at most its size.
        let mut before: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        if unsafe { libc::sched_getaffinity(0, size, &mut before) } != 0 {
            return;
        }
        let allowed: Vec<usize> = (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| unsafe { libc::CPU_ISSET(c, &before) })
            .collect();
        let current = usize::try_from(unsafe { libc::sched_getcpu() }).ok();
        let Ok(mut pinned) = PINNED.lock() else {
            return;
        };
        let load = |c: usize| pinned.get(c).copied().unwrap_or(0);
        // the least used CPU, the current one first among equals
        let Some(cpu) = allowed
            .iter()
            .copied()
            .min_by_key(|&c| (load(c), Some(c) != current, c))
        else {
            return;
        };
        let mut only: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        unsafe { libc::CPU_SET(cpu, &mut only) };
        if unsafe { libc::sched_setaffinity(0, size, &only) } != 0 {
            return;
        }
        if pinned.len() <= cpu {
            pinned.resize(cpu + 1, 0);
        }
        pinned[cpu] += 1;
        *pin = Some((cpu, before, 1));
    });
    LoopPin(std::marker::PhantomData)
}

impl Drop for LoopPin {
    fn drop(&mut self) {
        PIN.with(|pin| {
            let mut pin = pin.borrow_mut();
            let Some((cpu, before, holders)) = pin.as_mut() else {
                return;
            };
            *holders -= 1;
            if *holders > 0 {
                return;
            }
            let size = std::mem::size_of::<libc::cpu_set_t>();
            // SAFETY: restores the set read when the thread was pinned.
            unsafe { libc::sched_setaffinity(0, size, before) };
            if let Ok(mut pinned) = PINNED.lock() {
                if let Some(n) = pinned.get_mut(*cpu) {
                    *n = n.saturating_sub(1);
                }
            }
            *pin = None;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::pin_loop_thread;

    fn cpus() -> Vec<usize> {
        // SAFETY: as in pin_loop_thread.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        assert_eq!(unsafe { libc::sched_getaffinity(0, size, &mut set) }, 0);
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
            .collect()
    }

    // one test: pins held by another test at the same time would change which CPU is free
    #[test]
    fn a_loop_is_pinned_to_one_cpu_until_its_last_pin_is_dropped_and_parallel_loops_spread() {
        std::thread::spawn(|| {
            let before = cpus();
            let outer = pin_loop_thread();
            let pinned = cpus();
            assert_eq!(pinned.len(), 1, "one CPU: {pinned:?}");
            assert!(before.contains(&pinned[0]));
            let inner = pin_loop_thread();
            assert_eq!(cpus(), pinned, "a second app of the loop: the same CPU");
            drop(inner);
            assert_eq!(cpus(), pinned, "still held by the first");
            drop(outer);
            assert_eq!(cpus(), before, "its CPUs back");
        })
        .join()
        .unwrap();
        if cpus().len() < 2 {
            return; // one CPU: nothing to spread over
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
        let done_rx = std::sync::Arc::new(std::sync::Mutex::new(done_rx));
        let threads: Vec<_> = (0..2)
            .map(|_| {
                let tx = tx.clone();
                let done = done_rx.clone();
                std::thread::spawn(move || {
                    let _pin = pin_loop_thread();
                    tx.send(cpus()[0]).unwrap();
                    let _ = done.lock().unwrap().recv();
                })
            })
            .collect();
        let a = rx.recv().unwrap();
        let b = rx.recv().unwrap();
        drop(done_tx);
        for t in threads {
            t.join().unwrap();
        }
        assert_ne!(a, b, "two loops at once on two CPUs");
    }
}
