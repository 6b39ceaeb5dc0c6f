//! Loops that run once, long, in the browser's engine. WebAssembly has no on-stack
//! replacement: V8 first runs every function in its baseline tier (Liftoff) and swaps in
//! the optimised code (TurboFan) only at the function's next call, so a loop inside a
//! function called once (a pass over every node of a run) runs unoptimised for all of
//! the first run, two to three times slower. Each chunk of such a loop in a call of its
//! own gets the optimised code after the first few chunks. Natively the chunks cost a
//! call each (a few nanoseconds a thousand items).

use std::ops::Range;

/// Items a chunk holds: small enough that the first run's unoptimised chunks are a small
/// share of a pass over the full model's nodes, large enough that a call a chunk is
/// nothing.
pub const CHUNK: usize = 2048;

/// Calls `f` on `0..n` in consecutive ranges of [`CHUNK`] items, in order, each in a call of
/// [`chunk`] (not inlined), so the same work as `f(0..n)` and the same results bit for bit.
///
/// ```
/// let mut seen = Vec::new();
/// spaceframe::tier::in_chunks(5000, |r| seen.extend(r));
/// assert_eq!(seen, (0..5000).collect::<Vec<_>>());
/// ```
pub fn in_chunks(n: usize, mut f: impl FnMut(Range<usize>)) {
    let mut start = 0;
    while start < n {
        let end = n.min(start + CHUNK);
        chunk(&mut f, start..end);
        start = end;
    }
}

/// One chunk of [`in_chunks`]: a function of its own for each loop body, called once a
/// chunk, which the engine optimises after its first calls.
#[inline(never)]
fn chunk<F: FnMut(Range<usize>)>(f: &mut F, r: Range<usize>) {
    f(r)
}

/// [`in_chunks`] for a loop that may fail: stops at the first chunk that returns an error
/// (the chunks before it done, as a loop stopping at the same item would have done them).
///
/// ```
/// let mut done = 0;
/// let r = spaceframe::tier::try_in_chunks(5000, |r| {
///     done = r.end;
///     if r.contains(&4321) { Err(4321) } else { Ok(()) }
/// });
/// let end = 4321_usize.next_multiple_of(spaceframe::tier::CHUNK).min(5000);
/// assert_eq!((r, done), (Err(4321), end));
/// ```
pub fn try_in_chunks<E>(
    n: usize,
    mut f: impl FnMut(Range<usize>) -> Result<(), E>,
) -> Result<(), E> {
    let mut start = 0;
    while start < n {
        let end = n.min(start + CHUNK);
        try_chunk(&mut f, start..end)?;
        start = end;
    }
    Ok(())
}

/// One chunk of [`try_in_chunks`] (see [`chunk`]).
#[inline(never)]
fn try_chunk<E, F: FnMut(Range<usize>) -> Result<(), E>>(
    f: &mut F,
    r: Range<usize>,
) -> Result<(), E> {
    f(r)
}

/// Calls `f` on each item of `items`, in order, [`CHUNK`] items a call of a non-inlined
/// function (see [`in_chunks`]): for a one-call loop over an iterator.
///
/// ```
/// let mut sum = 0;
/// spaceframe::tier::for_each(1..=5000_u64, |k| sum += k);
/// assert_eq!(sum, 5000 * 5001 / 2);
/// ```
pub fn for_each<I: Iterator>(mut items: I, mut f: impl FnMut(I::Item)) {
    while take_chunk(&mut items, &mut f) {}
}

/// Up to [`CHUNK`] items of [`for_each`]; whether there were any.
#[inline(never)]
fn take_chunk<I: Iterator, F: FnMut(I::Item)>(items: &mut I, f: &mut F) -> bool {
    let mut any = false;
    for item in items.by_ref().take(CHUNK) {
        f(item);
        any = true;
    }
    any
}

/// The items of `items` in a vector, gathered by [`for_each`].
pub fn collect<I: ExactSizeIterator>(items: I) -> Vec<I::Item> {
    let mut out = Vec::with_capacity(items.len());
    for_each(items, |x| out.push(x));
    out
}
