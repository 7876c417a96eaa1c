//! Blocks decoded on several threads: a whole image straight into its planes (each thread
//! takes the next block and writes its rows in place), or a stream of blocks in row order with
//! a bounded number decoded ahead, for the streamed bake.

use super::block::BlockDecoder;
use super::file::ExrFile;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};

/// Threads that decode blocks: the machine's cores, at most 16.
pub(crate) fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(16)
}

/// Decodes every block of `file` into one plane (row-major, width × height) per channel of
/// `want`. The error, if any, is the first failing block's.
pub(crate) fn read_planes(file: &ExrFile, want: &[usize]) -> Result<Vec<Vec<f32>>, String> {
    let (w, h) = (file.width, file.height);
    let mut planes: Vec<Vec<f32>> = want.iter().map(|_| vec![0f32; w * h]).collect();
    planes.iter().for_each(|p| huge_pages(p));
    let batches = file.batches();
    let mut jobs: Vec<(usize, Vec<&mut [f32]>)> = (0..batches.len()).map(|b| (b, Vec::new())).collect();
    for plane in planes.iter_mut() {
        let mut rest = plane.as_mut_slice();
        for (job, blocks) in jobs.iter_mut().zip(&batches) {
            let (rows, tail) = rest.split_at_mut(file.batch_rows(blocks).len() * w);
            job.1.push(rows);
            rest = tail;
        }
    }
    let queue = Mutex::new(jobs.into_iter());
    let failed = AtomicBool::new(false);
    let errors: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads().min(batches.len()) {
            s.spawn(|| {
                let mut decoder = BlockDecoder::new();
                while !failed.load(Ordering::Relaxed) {
                    // Blocks are taken in order, so when one fails every earlier one was taken.
                    let Some((b, mut out)) = queue.lock().unwrap_or_else(|p| p.into_inner()).next() else { break };
                    if let Err(e) = decoder.decode(file, batches[b].clone(), want, &mut out) {
                        failed.store(true, Ordering::Relaxed);
                        errors.lock().unwrap_or_else(|p| p.into_inner()).push((b, e));
                    }
                }
            });
        }
    });
    match errors.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().min_by_key(|(b, _)| *b) {
        Some((_, e)) => Err(e),
        None => Ok(planes),
    }
}

/// Asks Linux for transparent huge pages under a plane about to be written (as numpy does for
/// its arrays): a 4096² f32 plane then takes 32 page faults, not 16384. Measured on a 4096²
/// one-channel f32 EXR without compression: 35 ms to read whole without, 24 ms with.
fn huge_pages(plane: &[f32]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let (at, end) = (plane.as_ptr() as usize, plane.as_ptr() as usize + std::mem::size_of_val(plane));
        let (from, to) = (at.next_multiple_of(HUGE), end & !(HUGE - 1));
        if to > from {
            // SAFETY: advice on whole pages inside the plane's own allocation; it changes no
            // contents, and a refusal (no THP, another kernel) changes only the speed.
            unsafe { libc::madvise(from as *mut libc::c_void, to - from, libc::MADV_HUGEPAGE) };
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = plane;
}

/// One decoded block: a rows × width plane per wanted channel.
type Decoded = Result<Vec<Vec<f32>>, String>;

/// Planes handed back for the workers to decode into again.
type Pool = Arc<Mutex<Vec<Vec<f32>>>>;

/// The blocks of `file` in row order, a run of them ([`ExrFile::batches`]) at a time,
/// decoded ahead on worker threads, at most `ahead` runs held at once; the planes of a run the
/// reader is done with come back through [`BlockStream::recycle`], so a stream allocates only
/// its first few.
pub(crate) struct BlockStream {
    /// How many runs the file has.
    runs: usize,
    jobs: Option<mpsc::Sender<(usize, mpsc::SyncSender<Decoded>)>>,
    pending: VecDeque<mpsc::Receiver<Decoded>>,
    submitted: usize,
    ahead: usize,
    pool: Pool,
    workers: Vec<std::thread::JoinHandle<()>>,
}

impl BlockStream {
    pub(crate) fn new(file: Arc<ExrFile>, want: Vec<usize>) -> Self {
        let (jobs, queue) = mpsc::channel::<(usize, mpsc::SyncSender<Decoded>)>();
        let queue = Arc::new(Mutex::new(queue));
        let pool: Pool = Arc::new(Mutex::new(Vec::new()));
        let batches = Arc::new(file.batches());
        let n = threads().min(batches.len()).max(1);
        let workers = (0..n)
            .map(|_| {
                let (file, queue, want, pool, batches) = (file.clone(), queue.clone(), want.clone(), pool.clone(), batches.clone());
                std::thread::spawn(move || {
                    let mut decoder = BlockDecoder::new();
                    loop {
                        let job = queue.lock().unwrap_or_else(|p| p.into_inner()).recv();
                        let Ok((b, reply)) = job else { break };
                        let blocks = batches[b].clone();
                        let rows = file.batch_rows(&blocks).len() * file.width;
                        let mut planes: Vec<Vec<f32>> = want
                            .iter()
                            .map(|_| {
                                let mut p = pool.lock().unwrap_or_else(|p| p.into_inner()).pop().unwrap_or_default();
                                p.resize(rows, 0.0);
                                p
                            })
                            .collect();
                        let mut out: Vec<&mut [f32]> = planes.iter_mut().map(|p| p.as_mut_slice()).collect();
                        let result = decoder.decode(&file, blocks, &want, &mut out).map(|()| planes);
                        // The stream may have been dropped meanwhile; nothing waits then.
                        let _ = reply.send(result);
                    }
                })
            })
            .collect();
        Self { runs: batches.len(), jobs: Some(jobs), pending: VecDeque::new(), submitted: 0, ahead: 2 * n, pool, workers }
    }

    /// The next run's planes, or `None` after the last.
    pub(crate) fn next_block(&mut self) -> Option<Decoded> {
        while self.pending.len() < self.ahead && self.submitted < self.runs {
            let (reply, result) = mpsc::sync_channel(1);
            let sent = self.jobs.as_ref().is_some_and(|j| j.send((self.submitted, reply)).is_ok());
            if !sent {
                return Some(Err("internal: the OpenEXR decoding threads stopped".into()));
            }
            self.pending.push_back(result);
            self.submitted += 1;
        }
        let next = self.pending.pop_front()?;
        Some(next.recv().unwrap_or_else(|_| Err("internal: an OpenEXR decoding thread stopped".into())))
    }

    /// Hands a run's planes back to be decoded into again.
    pub(crate) fn recycle(&self, planes: Vec<Vec<f32>>) {
        self.pool.lock().unwrap_or_else(|p| p.into_inner()).extend(planes);
    }
}

impl Drop for BlockStream {
    fn drop(&mut self) {
        // Closing the queue ends each worker after its current block.
        self.jobs = None;
        self.pending.clear();
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}
