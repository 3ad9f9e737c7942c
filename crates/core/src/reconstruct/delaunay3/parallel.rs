//! Parallel insertion on more than two threads, and on two when the split at a plane
//! ([`super::split`]) does not pay (small or hollow clouds, a flat half).
//!
//! After Geogram's parallel Delaunay (Lévy): the tetrahedra live
//! in shared atomic arrays with an owner word each; a thread inserting a point locks
//! every tetrahedron it reads (the walk, then the conflict zone and its neighbours)
//! with a compare-and-swap, and an insertion that meets a lock held by another
//! thread is deferred: nothing was changed yet.
//!
//! Unlike Geogram, a thread keeps its locks on finite tetrahedra for its next [`KEEP`]
//! locks (see [`ThreadStore`]): the points of a run come in Hilbert order, so nearly
//! every tetrahedron an insertion reads was made or read by the same thread just
//! before, and holding it again costs a load instead of an atomic exchange and an
//! unlock. Older locks go back after an insertion, so the other thread, coming later
//! to where this one was, is not refused there (keeping every lock for the whole pass
//! refused about 9 % of a 1M-point round, along the whole border between the runs;
//! this keeps it to where the runs meet, about 2 %). Hull tetrahedra (which a point
//! outside the hull may see far along it) are unlocked after each insertion.
//!
//! The early BRIO rounds are inserted serially. Each later round is cut into one run
//! per thread along its Hilbert order, every other run backwards so that two threads
//! start at the curve's two ends and meet where their runs join; the points deferred
//! (those near the other run where they meet) go round again in a second parallel
//! pass when there are enough, else on one thread. Because the
//! perturbed Delaunay tetrahedralization is unique, the result is the serial one,
//! whatever the interleaving.

use super::insert::{self, Geometry, INF, NONE, Outcome, Scratch, Store, VecStore, insert_all};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Rounds smaller than this per thread are inserted serially.
const MIN_RUN: usize = 4096;

/// Tetrahedra reserved per point to insert (a uniform cloud makes about 6.5).
const PER_POINT: usize = 8;

/// Locks a thread keeps (its most recent ones, a few hundred insertions' worth):
/// older ones go back, so the other thread can reach where this one was long ago.
const KEEP: usize = 1 << 13;

/// Owner tag of a freed slot: its thread's tag with this bit, above every pass's
/// tags, so nobody acquires it (the thread that freed it takes it again).
const FREED: u32 = 1 << 31;

/// Tetrahedra in shared atomic arrays: 8 words per slot (corners, neighbours) and
/// an owner tag (see [`ThreadStore::acquire`]).
struct Shared {
    words: Vec<AtomicU32>,
    owner: Vec<AtomicU32>,
}

/// Slots filled per task when the arrays are made or read back.
const INIT_CHUNK: usize = 1 << 14;

impl Shared {
    fn from_vec(store: &VecStore, capacity: usize) -> Shared {
        let cap = capacity.max(store.tets.len());
        let live = store.tets.len();
        // Filled on every thread: the arrays are large (36 bytes a slot) and their
        // pages are first touched here.
        let words = (0..cap * 8)
            .into_par_iter()
            .with_min_len(INIT_CHUNK * 8)
            .map(|i| AtomicU32::new(if i < live * 8 { store.tets[i / 8][i % 8] } else { NONE }))
            .collect();
        let owner = (0..cap).into_par_iter().with_min_len(INIT_CHUNK).map(|_| AtomicU32::new(0)).collect();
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
}

/// The built tetrahedra, left in the shared arrays: the first `len` slots.
pub struct Built {
    sh: Shared,
    len: usize,
}

impl super::Records for Built {
    fn count(&self) -> usize {
        self.len
    }
    #[inline]
    fn record(&self, t: usize) -> [u32; 8] {
        let w = &self.sh.words[t * 8..t * 8 + 8];
        std::array::from_fn(|k| w[k].load(Ordering::Relaxed))
    }
}

/// One thread's view of the shared store in one pass.
///
/// Locks are sticky: a tetrahedron this thread locks stays its own for its next
/// [`KEEP`] locks (no unlocking after each insertion, so a tetrahedron met again, as
/// most are, costs a load, not a compare-and-swap); older ones go back after an
/// insertion, so only where both threads are at the same time is one refused.
/// Each pass has its own tags
/// (`floor + 1 ..= floor + threads`); a tag at or below `floor` is a lock from an
/// earlier pass, free to take. Every write is to a tetrahedron the writer holds,
/// and a live tetrahedron's neighbours are live, so a thread only reaches the
/// other's tetrahedra through its own, and is refused there.
struct ThreadStore<'a> {
    sh: &'a Shared,
    /// This thread's tag in this pass.
    me: u32,
    /// Tags above this are this pass's.
    floor: u32,
    /// Free slots this thread owns (reachable by nobody).
    pool: Vec<u32>,
    /// Hull tetrahedra locked by the current insertion: these locks are not sticky
    /// (a point outside the hull may see facets far along it, and both threads'
    /// runs begin and end on the hull), they go back when the insertion ends.
    hull: Vec<u32>,
    /// Tetrahedra this thread locked, oldest first (some since freed or let go).
    kept: std::collections::VecDeque<u32>,
}

impl ThreadStore<'_> {
    #[inline]
    fn word(&self, t: u32, k: usize) -> &AtomicU32 {
        &self.sh.words[t as usize * 8 + k]
    }

    /// Lock a live tetrahedron to start a walk from (false: another thread's or free).
    fn start(&mut self, t: u32) -> bool {
        let ok = (t as usize) < self.sh.capacity()
            && self.acquire(t)
            && (self.word(t, 0).load(Ordering::Relaxed) != NONE
                || self.word(t, 1).load(Ordering::Relaxed) != NONE);
        self.release();
        ok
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
        if v.contains(&INF) {
            self.hull.push(t);
        }
    }
    #[inline]
    fn set_nbr(&mut self, t: u32, f: usize, n: u32) {
        self.word(t, 4 + (f & 3)).store(n, Ordering::Relaxed);
    }
    #[inline]
    fn acquire(&mut self, t: u32) -> bool {
        let o = &self.sh.owner[t as usize];
        let tag = o.load(Ordering::Relaxed);
        if tag == self.me {
            return true;
        }
        // Another thread's this pass; or an old tag, which only a thread of this
        // pass can replace (with its own): a failed exchange is a refusal too.
        if tag > self.floor || o.compare_exchange(tag, self.me, Ordering::Acquire, Ordering::Relaxed).is_err()
        {
            return false;
        }
        if self.verts(t).contains(&INF) {
            self.hull.push(t);
        }
        self.kept.push_back(t);
        true
    }
    #[inline]
    fn release(&mut self) {
        // Hull tetrahedra go back (Release: the next holder sees what was written),
        // unless this insertion deleted them: freed slots stay in the pool.
        for &t in &self.hull {
            let b = t as usize * 8;
            let w = &self.sh.words[b..b + 2];
            if w[0].load(Ordering::Relaxed) != NONE || w[1].load(Ordering::Relaxed) != NONE {
                self.sh.owner[t as usize].store(self.floor, Ordering::Release);
            }
        }
        self.hull.clear();
        // The oldest locks go back, unless freed (tagged `FREED`) or let go already.
        while self.kept.len() > KEEP {
            let t = self.kept.pop_front().unwrap_or(0) as usize;
            let o = &self.sh.owner[t];
            if o.load(Ordering::Relaxed) == self.me {
                o.store(self.floor, Ordering::Release);
            }
        }
    }
    #[inline]
    fn release_all_but_last(&mut self) {}
    #[inline]
    fn reserve(&mut self, count: usize) -> bool {
        self.pool.len() >= count
    }
    #[inline]
    fn take(&mut self) -> u32 {
        // After `reserve`: the pool is not empty. Nobody else can reach the slot.
        let t = self.pool.pop().unwrap_or(NONE);
        self.sh.owner[t as usize].store(self.me, Ordering::Relaxed);
        self.kept.push_back(t);
        t
    }
    #[inline]
    fn free(&mut self, t: u32) {
        // Tagged freed: a stale pointer from either thread is refused, and the lock
        // is not let go with the old ones.
        self.word(t, 0).store(NONE, Ordering::Relaxed);
        self.word(t, 1).store(NONE, Ordering::Relaxed);
        self.sh.owner[t as usize].store(self.me | FREED, Ordering::Relaxed);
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
pub fn build(g: &Geometry, quad: [u32; 4], threads: usize, rounds: &[usize]) -> (Built, Vec<(u32, u32)>) {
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
        let len = vstore.tets.len();
        return (Built { sh: Shared::from_vec(&vstore, len), len }, dups);
    }
    let live = vstore.tets.len();
    // Room for every pass's pools (8 slots a point, less what is freed and reused):
    // growing later would copy the arrays on one thread.
    let mut sh = Shared::from_vec(
        &vstore,
        live + (n - serial_end) * PER_POINT + (n - serial_end) / 8 + 4096 * threads,
    );
    // Per-thread pools: thread k gets ids k + 1; free slots locked by their owner.
    let mut pools: Vec<Vec<u32>> = vec![Vec::new(); threads];
    pools[0] = std::mem::take(&mut vstore.free);
    let mut next_fresh = live;
    let mut scratches: Vec<Scratch> =
        (0..threads).map(|k| Scratch::new(0x9E37_79B9 ^ (k as u64 + 1))).collect();
    drop(vstore);
    // Lock tags of the current pass are above `floor` (see `ThreadStore`).
    let mut floor = 0u32;
    let span = threads as u32 + 1;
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
            // Odd runs go backwards: with two threads both start far apart (the two
            // ends of the curve) and meet only at the end, where their runs join, so a
            // thread that starts late is not shut out by the other's locks.
            let chunk = len.div_ceil(threads);
            let mut owned: Vec<Vec<u32>> = pending.chunks(chunk).map(<[u32]>::to_vec).collect();
            for run in owned.iter_mut().skip(1).step_by(2) {
                run.reverse();
            }
            let runs: Vec<&[u32]> = owned.iter().map(Vec::as_slice).collect();
            for (k, run) in runs.iter().enumerate() {
                let want = run.len() * PER_POINT + 1024;
                let have = pools[k].len();
                if have < want {
                    pools[k].extend(next_fresh as u32..(next_fresh + want - have) as u32);
                    next_fresh += want - have;
                }
            }
            let starts: Vec<u32> = runs
                .iter()
                .map(|run| {
                    let mut ts = ThreadStore {
                        sh: &sh,
                        me: floor + span,
                        floor,
                        pool: Vec::new(),
                        hull: Vec::new(),
                        kept: Default::default(),
                    };
                    walk_to(&mut ts, &mut scratches[0], g, run[0], hint)
                })
                .collect();
            // Each start is its thread's before the pass: a thread that starts late
            // still has somewhere to begin.
            for (k, &t) in starts.iter().enumerate() {
                let b = t as usize * 8;
                if !(0..4).any(|c| sh.words[b + c].load(Ordering::Relaxed) == INF) {
                    sh.owner[t as usize].store(floor + k as u32 + 1, Ordering::Relaxed);
                }
            }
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
                    let mut ts = ThreadStore {
                        sh: shared,
                        me: floor + k as u32 + 1,
                        floor,
                        pool,
                        hull: Vec::new(),
                        kept: Default::default(),
                    };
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
            floor += span;
            // Back in the round's Hilbert order (internal numbers follow it).
            left.sort_unstable();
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
            pools[0].extend(next_fresh as u32..(next_fresh + need) as u32);
            next_fresh += need;
        }
        let mut ts = ThreadStore {
            sh: &sh,
            me: floor + 1,
            floor,
            pool: std::mem::take(&mut pools[0]),
            hull: Vec::new(),
            kept: Default::default(),
        };
        let mut stuck = Vec::new();
        hint = insert_all(&mut ts, &mut scratches[0], g, &pending, hint, &mut dups, &mut stuck);
        debug_assert!(stuck.is_empty(), "a lone thread was refused");
        pools[0] = ts.pool;
        floor += span;
        hint = live_tet(&sh, hint);
    }
    (Built { sh, len: next_fresh }, dups)
}

/// Walk (read-only, nothing else running) from `from` to a tetrahedron near point `v`.
fn walk_to(ts: &mut ThreadStore, s: &mut Scratch, g: &Geometry, v: u32, from: u32) -> u32 {
    let mut t = from;
    for _ in 0..1_000_000 {
        let tv = ts.verts(t);
        if let Some(i) = tv.iter().position(|&x| x == INF) {
            // Outside the hull: done if the point sees this facet, else step inside
            // (stopping at the first hull tetrahedron would give every run the same
            // start when the walk begins at one).
            if g.conflict(tv, v) {
                return t;
            }
            t = ts.nbr(t, i);
            s.steps += 1;
            continue;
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
