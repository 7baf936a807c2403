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

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::Mutex;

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
