//! Work spread over every core, for the CPU's long passes (ground truths, viewer atlases),
//! with the same results in the same order as a serial loop.

/// Maps `f` over `0..n` on every core, in order, handing out `chunk` indices at a time
/// (rows of a ground-truth image, so that every thread gets near and far parts; blocks of a
/// viewer atlas); `None` if a worker panicked. Where threads cannot start (wasm32) it maps
/// on the calling thread.
pub fn parallel_map<T: Send, F: Fn(usize) -> T + Sync>(n: usize, chunk: usize, f: F) -> Option<Vec<T>> {
    let chunk = chunk.max(1);
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    if threads == 1 || cfg!(target_arch = "wasm32") {
        return std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (0..n).map(&f).collect())).ok();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut parts: Vec<(usize, Vec<T>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let start = next.fetch_add(chunk, std::sync::atomic::Ordering::Relaxed);
                        if start >= n {
                            break done;
                        }
                        done.push((start, (start..(start + chunk).min(n)).map(&f).collect::<Vec<T>>()));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().ok())
            .collect::<Option<Vec<_>>>()
            .map(|p| p.into_iter().flatten().collect())
    })?;
    parts.sort_by_key(|(start, _)| *start);
    Some(parts.into_iter().flat_map(|(_, v)| v).collect())
}
