//! A small deterministic parallel map: independent tasks on worker threads, results in input
//! order, progress events in the order a single thread would give them.
//!
//! [`ordered_map`] runs `work(i, &items[i], emit)` for every item on up to [`threads`] scoped
//! threads (`std::thread::scope`); each task depends only on its own input, so the results are
//! bit-identical to a single-threaded run whatever the number of threads. The caller's
//! progress sink is called only on the calling thread (it need not be `Send`): the events of
//! the lowest unfinished task are forwarded as they come, those of later tasks are held until
//! every earlier task has finished (consecutive events that [`Coalesce`] says replace each other,
//! e.g. simulated steps, are held as the last one only). The sink thus sees the event stream of
//! the sequential run, with the held tasks' intermediate steps left out.
//!
//! Maps nest (the suite's scenarios, each one's replays): however deep, at most [`threads`]
//! tasks compute at once (a worker takes a turn per task; a worker waiting for the map it called
//! lends its turn), so nesting never oversubscribes the cores.

use std::cell::Cell;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Condvar, Mutex};

/// The worker threads [`ordered_map`] uses: 0 means the machine's cores (the default).
static THREADS: AtomicUsize = AtomicUsize::new(0);

/// Sets the number of worker threads for [`ordered_map`] (`gaitlab validate --threads N`);
/// 0 restores the default, the machine's cores.
pub fn set_threads(n: usize) {
    THREADS.store(n, Ordering::Relaxed);
}

/// The number of worker threads [`ordered_map`] uses.
pub fn threads() -> usize {
    match THREADS.load(Ordering::Relaxed) {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

/// Events whose later one makes an earlier one redundant while they are held (a simulated
/// step after a simulated step).
pub trait Coalesce {
    /// True if `self` may be dropped when `next` follows it directly.
    fn replaced_by(&self, next: &Self) -> bool;
}

/// The tasks running now, on the worker threads of every [`ordered_map`] (nested ones too): at
/// most [`threads`] of them compute at once, however deep the maps nest (a scenario on one
/// worker, its replays on others), so the cores are not oversubscribed.
static RUNNING: Mutex<usize> = Mutex::new(0);
static TURN_FREED: Condvar = Condvar::new();

thread_local! {
    /// Whether this thread holds one of the [`RUNNING`] turns.
    static HOLDS_TURN: Cell<bool> = const { Cell::new(false) };
}

/// Takes one of the [`RUNNING`] turns for this thread, waiting for one to be free.
fn take_turn() {
    let mut running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
    while *running >= threads() {
        running = TURN_FREED.wait(running).unwrap_or_else(|e| e.into_inner());
    }
    *running += 1;
    HOLDS_TURN.with(|h| h.set(true));
}

/// Gives this thread's turn back.
fn give_turn() {
    HOLDS_TURN.with(|h| h.set(false));
    let mut running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
    *running -= 1;
    TURN_FREED.notify_one();
}

/// A worker's turn to run a task: taken when made, given back when dropped.
struct Turn;

impl Turn {
    fn take() -> Turn {
        take_turn();
        Turn
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        give_turn();
    }
}

/// A worker waiting for the map it called: its turn given back while it waits (if it holds
/// one), taken again when dropped.
struct Lend(bool);

impl Lend {
    fn turn() -> Lend {
        let holds = HOLDS_TURN.with(|h| h.get());
        if holds {
            give_turn();
        }
        Lend(holds)
    }
}

impl Drop for Lend {
    fn drop(&mut self) {
        if self.0 {
            take_turn();
        }
    }
}

/// Sets its flag when dropped during a panic.
struct StopOnUnwind<'a>(&'a AtomicBool);

impl Drop for StopOnUnwind<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// The payload a worker unwinds with when the calling thread has stopped.
struct Cancelled;

enum Msg<E> {
    Event(usize, E),
    Done(usize),
}

/// `work` on every item, on [`threads`] threads; results in the order of `items`, events to
/// `sink` in sequential order (see the module documentation). With one thread (or one item)
/// everything runs on the calling thread, events straight to `sink`.
pub fn ordered_map<T, R, E, W>(items: &[T], work: W, sink: &mut dyn FnMut(E)) -> Vec<R>
where
    T: Sync,
    R: Send,
    E: Send + Coalesce,
    W: Fn(usize, &T, &mut dyn FnMut(E)) -> R + Sync,
{
    ordered_map_with_done(items, work, sink, &mut |_, _| {})
}

/// [`ordered_map`], and `done(i, &result)` on the calling thread for every task in order, right
/// after its last event (so a sink sees each task's end where a sequential run would show it).
pub fn ordered_map_with_done<T, R, E, W>(
    items: &[T],
    work: W,
    sink: &mut dyn FnMut(E),
    done: &mut dyn FnMut(usize, &R),
) -> Vec<R>
where
    T: Sync,
    R: Send,
    E: Send + Coalesce,
    W: Fn(usize, &T, &mut dyn FnMut(E)) -> R + Sync,
{
    let threads = threads().min(items.len());
    if threads <= 1 {
        return items
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let r = work(i, t, &mut *sink);
                done(i, &r);
                r
            })
            .collect();
    }
    let next = AtomicUsize::new(0);
    // While its workers run, a calling thread that is itself a worker gives its turn back.
    let _turn_lent = Lend::turn();
    // Set when the calling thread unwinds (its sink panicked, e.g. Python's Ctrl-C): the workers
    // then stop at their next event instead of running every remaining task.
    let stop = AtomicBool::new(false);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    let (tx, rx) = mpsc::channel::<Msg<E>>();
    std::thread::scope(|s| {
        for _ in 0..threads {
            let tx = tx.clone();
            let (next, results, work, stop) = (&next, &results, &work, &stop);
            s.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let _turn = Turn::take();
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let r = work(i, item, &mut |e| {
                    if stop.load(Ordering::Relaxed) {
                        std::panic::resume_unwind(Box::new(Cancelled));
                    }
                    let _ = tx.send(Msg::Event(i, e));
                });
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                let _ = tx.send(Msg::Done(i));
            });
        }
        drop(tx);
        let _stop_on_unwind = StopOnUnwind(&stop);
        // The calling thread forwards the events in order until every worker has hung up.
        let mut head = 0;
        let mut held: BTreeMap<usize, Vec<E>> = BTreeMap::new();
        let mut finished = vec![false; items.len()];
        for msg in rx {
            match msg {
                Msg::Event(i, e) if i == head => sink(e),
                Msg::Event(i, e) => {
                    let buf = held.entry(i).or_default();
                    if buf.last().is_some_and(|l| l.replaced_by(&e)) {
                        buf.pop();
                    }
                    buf.push(e);
                }
                Msg::Done(i) => {
                    finished[i] = true;
                    while head < finished.len() && finished[head] {
                        {
                            let results = results.lock().unwrap_or_else(|e| e.into_inner());
                            if let Some(r) = &results[head] {
                                done(head, r);
                            }
                        }
                        head += 1;
                        for e in held.remove(&head).unwrap_or_default() {
                            sink(e);
                        }
                    }
                }
            }
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every task ran (a panicking task panics the scope first)"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    struct Tick;

    impl Coalesce for Tick {
        fn replaced_by(&self, _: &Tick) -> bool {
            true
        }
    }

    /// A scenario's replays inside a suite's scenarios: maps nested two deep on two threads
    /// each would compute four tasks at once on two cores; the turns keep it to two, and the
    /// results stay in order.
    #[test]
    fn nested_maps_compute_at_most_threads_tasks_at_once() {
        set_threads(2);
        let running = AtomicUsize::new(0);
        let peak = AtomicUsize::new(0);
        let outer: Vec<usize> = (0..4).collect();
        let results = ordered_map(
            &outer,
            |i, _, _: &mut dyn FnMut(Tick)| {
                let inner: Vec<usize> = (0..3).collect();
                ordered_map(
                    &inner,
                    |j, _, emit: &mut dyn FnMut(Tick)| {
                        let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                        peak.fetch_max(now, Ordering::SeqCst);
                        std::thread::sleep(Duration::from_millis(20));
                        emit(Tick);
                        running.fetch_sub(1, Ordering::SeqCst);
                        10 * i + j
                    },
                    &mut |_| {},
                )
            },
            &mut |_| {},
        );
        let expected: Vec<Vec<usize>> = (0..4)
            .map(|i| (0..3).map(|j| 10 * i + j).collect())
            .collect();
        assert_eq!(results, expected);
        let peak = peak.load(Ordering::SeqCst);
        assert!(
            (1..=2).contains(&peak),
            "{peak} tasks computed at once on 2 threads"
        );
    }
}
