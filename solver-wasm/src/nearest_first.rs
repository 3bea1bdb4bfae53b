//! The entry of the edge-graph searches' priority queues (Dijkstra, A*): a key and a vertex, ordered
//! so that std's `BinaryHeap`, a max-heap, pops the smallest key first (ties: the smaller vertex).

#[derive(Clone, Copy, PartialEq)]
pub(crate) struct NearestFirst(pub f64, pub u32);

impl Eq for NearestFirst {}

impl PartialOrd for NearestFirst {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for NearestFirst {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}
