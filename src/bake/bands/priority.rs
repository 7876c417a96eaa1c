//! Sharing the CPU with a CPU device: where lavapipe runs the dispatches on the same cores as
//! the decoder and the encoders, the codecs step aside while a dispatch runs.

/// The niceness of the decoder and encoder threads where the device runs on the CPU, so the
/// device's threads get the cores first and the codecs take what they leave idle. Measured
/// (4096² and 8192² 16-bit → 8-bit PNG, lavapipe, 2 cores): the dispatches' GPU time in the
/// pipeline 260 → 148 ms and 749 → 510 ms (the roofline alone: 118 ms and 473 ms), wall
/// 0.49 → 0.46 s and 1.11 → 1.08 s, CPU seconds unchanged; niceness 10 gave 176 and 660 ms.
const CODEC_NICE: i32 = 19;

/// Lowers the calling thread's priority to [`CODEC_NICE`] where `yield_cores` (best effort: a
/// refusal changes nothing but the timing).
pub(in crate::bake) fn codec_thread(yield_cores: bool) {
    #[cfg(target_os = "linux")]
    if yield_cores {
        // SAFETY: plain syscalls on the calling thread (Linux gives each thread its own
        // niceness; PRIO_PROCESS with a thread id sets that thread's).
        unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::setpriority(libc::PRIO_PROCESS, tid, CODEC_NICE);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = yield_cores;
}
