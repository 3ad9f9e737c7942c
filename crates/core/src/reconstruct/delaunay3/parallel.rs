//! Parallel insertion, after Geogram's parallel Delaunay (Lévy): the tetrahedra live
//! in shared atomic arrays with an owner word each; a thread inserting a point locks
//! every tetrahedron it reads (the walk hand over hand, then the conflict zone and
//! its neighbours) with a compare-and-swap, and an insertion that meets a lock held
//! by another thread unlocks what it took and is deferred: nothing was changed yet.
//!
//! The early BRIO rounds are inserted serially. Each later round is cut into one run
//! per thread along its Hilbert order, so the threads work in separate regions and
//! meet only where their runs touch; the points they had to defer are inserted
//! afterwards on one thread. Because the perturbed Delaunay tetrahedralization is
//! unique, the result is the serial one, whatever the interleaving.

use super::insert::{self, Geometry, INF, NONE, Outcome, Scratch, Store, VecStore, insert_all};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Rounds smaller than this per thread are inserted serially.
const MIN_RUN: usize = 4096;

/// Tetrahedra reserved per point to insert (a uniform cloud makes about 6.5).
const PER_POINT: usize = 8;

/// Tetrahedra in shared atomic arrays: 8 words per slot (corners, neighbours) and
/// an owner (0: unlocked, else the id of the thread holding it).
struct Shared {
    words: Vec<AtomicU32>,
    owner: Vec<AtomicU32>,
}

impl Shared {
    fn from_vec(store: &VecStore, capacity: usize) -> Shared {
        let cap = capacity.max(store.tets.len());
        let mut words = Vec::with_capacity(cap * 8);
        for r in &store.tets {
            words.extend(r.iter().map(|&x| AtomicU32::new(x)));
        }
        words.resize_with(cap * 8, || AtomicU32::new(NONE));
        let owner = (0..cap).map(|_| AtomicU32::new(0)).collect();
        Shared { words, owner }
    }

    fn capacity(&self) -> usize {
        self.owner.len()
    }

    fn grow(&mut self, capacity: usize) {
        if capacity > self.capacity() {
            self.words.resize_with(capacity * 8, || AtomicU32::new(NONE));
            self.owner.resize_with(capacity, || AtomicU32::new(0));
        }
    }

    fn into_vec(self) -> VecStore {
        let words: Vec<u32> = self.words.into_iter().map(AtomicU32::into_inner).collect();
        let tets: Vec<[u32; 8]> = words.as_chunks::<8>().0.to_vec();
        VecStore { tets, free: Vec::new() }
    }
}

/// One thread's view of the shared store.
struct ThreadStore<'a> {
    sh: &'a Shared,
    me: u32,
    /// Locked by the current insertion, in order.
    held: Vec<u32>,
    /// Free slots this thread owns (locked by it, reachable by nobody).
    pool: Vec<u32>,
}

impl ThreadStore<'_> {
    #[inline]
    fn word(&self, t: u32, k: usize) -> &AtomicU32 {
        &self.sh.words[t as usize * 8 + k]
    }

    #[inline]
    fn unlock(&self, t: u32) {
        // Slots freed by this insertion stay locked: they belong to the pool now.
        if self.word(t, 0).load(Ordering::Relaxed) != NONE || self.word(t, 1).load(Ordering::Relaxed) != NONE
        {
            self.sh.owner[t as usize].store(0, Ordering::Release);
        }
    }

    /// Lock a live tetrahedron to start a walk from (false: locked elsewhere or free).
    fn start(&mut self, t: u32) -> bool {
        if t as usize >= self.sh.capacity() || !self.acquire(t) {
            return false;
        }
        if self.word(t, 0).load(Ordering::Relaxed) == NONE && self.word(t, 1).load(Ordering::Relaxed) == NONE
        {
            self.release();
            return false;
        }
        self.release();
        true
    }
}

impl Store for ThreadStore<'_> {
    #[inline]
    fn verts(&self, t: u32) -> [u32; 4] {
        let b = t as usize * 8;
        let w = &self.sh.words[b..b + 4];
        [
            w[0].load(Ordering::Relaxed),
            w[1].load(Ordering::Relaxed),
            w[2].load(Ordering::Relaxed),
            w[3].load(Ordering::Relaxed),
        ]
    }
    #[inline]
    fn nbr(&self, t: u32, f: usize) -> u32 {
        self.word(t, 4 + (f & 3)).load(Ordering::Relaxed)
    }
    #[inline]
    fn write(&mut self, t: u32, v: [u32; 4], n: [u32; 4]) {
        let b = t as usize * 8;
        let w = &self.sh.words[b..b + 8];
        for k in 0..4 {
            w[k].store(v[k], Ordering::Relaxed);
            w[4 + k].store(n[k], Ordering::Relaxed);
        }
    }
    #[inline]
    fn set_nbr(&mut self, t: u32, f: usize, n: u32) {
        self.word(t, 4 + (f & 3)).store(n, Ordering::Relaxed);
    }
    #[inline]
    fn acquire(&mut self, t: u32) -> bool {
        // Our own id in the owner word means a pooled (free) slot: not usable.
        if self.sh.owner[t as usize]
            .compare_exchange(0, self.me, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
        {
            self.held.push(t);
            true
        } else {
            false
        }
    }
    #[inline]
    fn release(&mut self) {
        for i in 0..self.held.len() {
            self.unlock(self.held[i]);
        }
        self.held.clear();
    }
    #[inline]
    fn release_all_but_last(&mut self) {
        if let Some(last) = self.held.pop() {
            self.release();
            self.held.push(last);
        }
    }
    #[inline]
    fn reserve(&mut self, count: usize) -> bool {
        self.pool.len() >= count
    }
    #[inline]
    fn take(&mut self) -> u32 {
        // After `reserve`: the pool is not empty.
        let t = self.pool.pop().unwrap_or(NONE);
        self.held.push(t);
        t
    }
    #[inline]
    fn free(&mut self, t: u32) {
        self.word(t, 0).store(NONE, Ordering::Relaxed);
        self.word(t, 1).store(NONE, Ordering::Relaxed);
        self.pool.push(t);
    }
    fn slots(&self) -> usize {
        self.sh.capacity()
    }
}

/// What one thread did in a parallel pass.
struct RunResult {
    pool: Vec<u32>,
    deferred: Vec<u32>,
    dups: Vec<(u32, u32)>,
    scratch: Scratch,
}

/// Build on `threads` threads. `rounds` are the BRIO rounds' boundaries.
pub fn build(g: &Geometry, quad: [u32; 4], threads: usize, rounds: &[usize]) -> (VecStore, Vec<(u32, u32)>) {
    let n = g.pts.len();
    let mut dups = Vec::new();
    let mut deferred = Vec::new();
    // Serial start: every round too small to share out.
    let first_par =
        rounds.windows(2).position(|w| w[1] - w[0] >= MIN_RUN * threads).unwrap_or(rounds.len() - 1);
    let serial_end = rounds[first_par];
    let mut vstore = VecStore::default();
    vstore.tets.reserve(serial_end * 7 + 16);
    let mut hint = insert::first_tet(&mut vstore, g, quad);
    let mut s0 = Scratch::new(0x2545_F491_4F6C_DD1D);
    let early: Vec<u32> = (0..serial_end as u32).filter(|v| !quad.contains(v)).collect();
    hint = insert_all(&mut vstore, &mut s0, g, &early, hint, &mut dups, &mut deferred);
    if serial_end == n {
        return (vstore, dups);
    }
    let live = vstore.tets.len();
    let mut sh = Shared::from_vec(&vstore, live + (n - serial_end) * PER_POINT + 1024);
    // Per-thread pools: thread k gets ids k + 1; free slots locked by their owner.
    let mut pools: Vec<Vec<u32>> = vec![Vec::new(); threads];
    pools[0] = std::mem::take(&mut vstore.free);
    let mut next_fresh = live;
    let mut scratches: Vec<Scratch> =
        (0..threads).map(|k| Scratch::new(0x9E37_79B9 ^ (k as u64 + 1))).collect();
    for (k, pool) in pools.iter().enumerate() {
        for &t in pool {
            sh.owner[t as usize].store(k as u32 + 1, Ordering::Relaxed);
        }
    }
    drop(vstore);
    for w in rounds[first_par..].windows(2) {
        let mut pending: Vec<u32> = (w[0] as u32..w[1] as u32).filter(|v| !quad.contains(v)).collect();
        // Parallel passes while they make progress; the remainder serially.
        loop {
            let len = pending.len();
            if len < MIN_RUN * threads {
                break;
            }
            let need = len * PER_POINT + 1024 * threads;
            if sh.capacity() < next_fresh + need {
                sh.grow(next_fresh + need + need / 4);
            }
            // Hand out fresh slots and a starting tetrahedron near each run's first point.
            let chunk = len.div_ceil(threads);
            let runs: Vec<&[u32]> = pending.chunks(chunk).collect();
            for (k, run) in runs.iter().enumerate() {
                let want = run.len() * PER_POINT + 1024;
                let have = pools[k].len();
                if have < want {
                    for t in next_fresh..next_fresh + (want - have) {
                        sh.owner[t].store(k as u32 + 1, Ordering::Relaxed);
                        pools[k].push(t as u32);
                    }
                    next_fresh += want - have;
                }
            }
            let starts: Vec<u32> = runs
                .iter()
                .map(|run| {
                    let mut ts =
                        ThreadStore { sh: &sh, me: threads as u32 + 1, held: Vec::new(), pool: Vec::new() };
                    walk_to(&mut ts, &mut scratches[0], g, run[0], hint)
                })
                .collect();
            let mut taken: Vec<(Vec<u32>, Scratch)> = pools
                .iter_mut()
                .zip(scratches.iter_mut())
                .map(|(p, s)| (std::mem::take(p), std::mem::replace(s, Scratch::new(0))))
                .collect();
            let shared = &sh;
            let results: Vec<RunResult> = taken
                .par_drain(..)
                .enumerate()
                .map(|(k, (pool, mut scratch))| {
                    let Some(run) = runs.get(k) else {
                        return RunResult { pool, deferred: Vec::new(), dups: Vec::new(), scratch };
                    };
                    let mut ts =
                        ThreadStore { sh: shared, me: k as u32 + 1, held: Vec::with_capacity(64), pool };
                    let mut deferred = Vec::new();
                    let mut dups = Vec::new();
                    let mut hint = starts[k];
                    for (i, &v) in run.iter().enumerate() {
                        let next = run.get(i + 1).map(|&w| &g.pts[w as usize]);
                        match insert::insert(&mut ts, &mut scratch, g, v, hint, next) {
                            Outcome::Inserted(t) => hint = t,
                            Outcome::Duplicate(w) => dups.push((v, w)),
                            Outcome::NoRoom => {
                                deferred.extend_from_slice(&run[i..]);
                                break;
                            }
                            Outcome::Locked => {
                                deferred.push(v);
                                // The hint may be in another thread's hands now.
                                if !ts.start(hint) {
                                    hint = starts[k];
                                    if !ts.start(hint) {
                                        deferred.extend_from_slice(&run[i + 1..]);
                                        break;
                                    }
                                }
                            }
                        }
                    }
                    RunResult { pool: ts.pool, deferred, dups, scratch }
                })
                .collect();
            let mut left = Vec::new();
            for (k, r) in results.into_iter().enumerate() {
                pools[k] = r.pool;
                scratches[k] = r.scratch;
                left.extend(r.deferred);
                dups.extend(r.dups);
            }
            hint = live_tet(&sh, hint);
            if left.len() * 2 > len {
                pending = left;
                break;
            }
            pending = left;
        }
        // The rest on one thread (thread 1's pool; nobody else is running).
        let need = pending.len() * PER_POINT + 1024;
        if pools[0].len() < need {
            if sh.capacity() < next_fresh + need {
                sh.grow(next_fresh + need + need / 4);
            }
            for t in next_fresh..next_fresh + need {
                sh.owner[t].store(1, Ordering::Relaxed);
                pools[0].push(t as u32);
            }
            next_fresh += need;
        }
        let mut ts = ThreadStore { sh: &sh, me: 1, held: Vec::new(), pool: std::mem::take(&mut pools[0]) };
        let mut stuck = Vec::new();
        hint = insert_all(&mut ts, &mut scratches[0], g, &pending, hint, &mut dups, &mut stuck);
        debug_assert!(stuck.is_empty(), "a lone thread was refused");
        pools[0] = ts.pool;
        hint = live_tet(&sh, hint);
    }
    let mut out = sh.into_vec();
    out.tets.truncate(next_fresh);
    (out, dups)
}

/// Walk (read-only, nothing else running) from `from` to a tetrahedron near point `v`.
fn walk_to(ts: &mut ThreadStore, s: &mut Scratch, g: &Geometry, v: u32, from: u32) -> u32 {
    let mut t = from;
    for _ in 0..1_000_000 {
        let tv = ts.verts(t);
        if tv.contains(&INF) {
            return t;
        }
        let mut next = NONE;
        for f in 0..4 {
            let mut q = [&g.pts[v as usize]; 4];
            for k in 0..4 {
                if k != f {
                    q[k] = &g.pts[tv[k] as usize];
                }
            }
            if super::predicates::orient(q[0], q[1], q[2], q[3]) < 0 {
                next = ts.nbr(t, f);
                break;
            }
        }
        if next == NONE {
            return t;
        }
        t = next;
        s.steps += 1;
    }
    t
}

/// `t` if it is alive, else any live tetrahedron (nothing else running).
fn live_tet(sh: &Shared, t: u32) -> u32 {
    let alive = |t: usize| {
        let b = t * 8;
        sh.words[b].load(Ordering::Relaxed) != NONE || sh.words[b + 1].load(Ordering::Relaxed) != NONE
    };
    if (t as usize) < sh.capacity() && alive(t as usize) {
        return t;
    }
    (0..sh.capacity()).find(|&t| alive(t)).map_or(0, |t| t as u32)
}
