//! Node-to-bar adjacency in compressed rows (CSR), written once for the solver's
//! node-centric pass, the locality order and the frame metrics.

/// The bars around each of `n` nodes: node i's bar ends are the slots
/// `offset[i]..offset[i + 1]`, filled in bar order (a bar's first end, then its second),
/// each with the node at the bar's other end and the bar's index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Adjacency {
    /// Row starts, `n + 1` of them.
    pub offset: Vec<u32>,
    /// Per slot, the node at the other end of the bar.
    pub other: Vec<u32>,
    /// Per slot, the bar.
    pub bar: Vec<u32>,
}

impl Adjacency {
    /// The adjacency of `bars` (node index pairs) over `n` nodes.
    pub fn new(n: usize, bars: impl ExactSizeIterator<Item = [u32; 2]> + Clone) -> Self {
        // Both passes over the bars in chunks (see `crate::tier`).
        let mut offset = vec![0u32; n + 1];
        crate::tier::for_each(bars.clone(), |[a, b]| {
            offset[a as usize + 1] += 1;
            offset[b as usize + 1] += 1;
        });
        for i in 0..n {
            offset[i + 1] += offset[i];
        }
        let m = 2 * bars.len();
        let (mut other, mut bar) = (vec![0u32; m], vec![0u32; m]);
        let mut fill: Vec<u32> = offset[..n].to_vec();
        crate::tier::for_each(bars.enumerate(), |(e, [a, b])| {
            for (from, to) in [(a, b), (b, a)] {
                let slot = fill[from as usize] as usize;
                fill[from as usize] += 1;
                other[slot] = to;
                bar[slot] = e as u32;
            }
        });
        Self { offset, other, bar }
    }

    /// Node i's slots.
    #[inline]
    pub fn slots(&self, i: usize) -> std::ops::Range<usize> {
        self.offset[i] as usize..self.offset[i + 1] as usize
    }

    /// The number of bars at node i.
    #[inline]
    pub fn degree(&self, i: usize) -> usize {
        (self.offset[i + 1] - self.offset[i]) as usize
    }

    /// The nodes adjacent to node i, in slot order.
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.other[self.slots(i)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_hold_each_bar_at_both_ends_in_bar_order() {
        let bars = [[0u32, 1], [1, 2], [2, 0], [1, 3]];
        let a = Adjacency::new(4, bars.iter().copied());
        assert_eq!(a.offset, vec![0, 2, 5, 7, 8]);
        assert_eq!(a.neighbours(1), &[0, 2, 3]);
        assert_eq!(&a.bar[a.slots(1)], &[0, 1, 3]);
        assert_eq!(a.neighbours(3), &[1]);
        assert_eq!(a.degree(2), 2);
    }
}
