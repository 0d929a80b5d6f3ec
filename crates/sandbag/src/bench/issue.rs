//! The rate at which one core retires instructions: the roof of a pass that is bound by its
//! instruction stream rather than by memory or arithmetic, as the portable force pass is on a
//! CPU without AVX-512 (`results/roofline-2026-12-22.md`: about 10 % of both other roofs).
//!
//! Two loops in inline assembly, so that the instructions per iteration are known exactly
//! (compiled Rust would leave their number to the optimiser):
//!
//! - `PEAK`: sixteen integer adds in four independent chains (one add per chain and cycle is
//!   as many as four integer units take): about the most instructions per second a core with
//!   four integer units retires, a bound for any of the engine's passes.
//! - `MIX`: the portable force pass's own instruction mix with no dependencies between its
//!   instructions and every operand in L1: its most run instructions (`tools/instruction_mix.py
//!   --forms` on the 8 cm bed) in about the proportions it runs them: loads 39 %, stores 20 %,
//!   registers 41 % (the pass: 35, 20, 45 %). What a pass of that mix could reach if nothing
//!   waited on a latency, a branch or a cache miss.
//!
//! The instruction count of a stage is not measured here (this machine's VM has no hardware
//! counters): `bench/issue.sh` takes it from callgrind and sets the two side by side.

use std::time::Instant;

/// The instructions of one iteration of `PEAK`'s loop, its branch included.
pub const PEAK_INSTRUCTIONS: u64 = 18;
/// The instructions of one iteration of `MIX`'s loop, its branch included.
pub const MIX_INSTRUCTIONS: u64 = 46;

/// Instruction rates (per second): one core's from `measure`, which gives `None` where the
/// loops cannot run (not x86-64, or no AVX2); summed over threads in `Roofs`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IssueRates {
    /// `PEAK`: integer adds in four independent chains.
    pub peak: f64,
    /// `MIX`: the portable force pass's mix.
    pub mix: f64,
}

/// The best of three of each loop on this thread (the machine's drift only slows a loop).
pub fn measure() -> Option<IssueRates> {
    let best = |f: fn() -> Option<f64>| (0..3).filter_map(|_| f()).reduce(f64::max);
    Some(IssueRates {
        peak: best(peak_rate)?,
        mix: best(mix_rate)?,
    })
}

/// Instructions per second of `PEAK` (0.1-0.2 s on the project's VM).
fn peak_rate() -> Option<f64> {
    let iters: u64 = 50_000_000;
    let t = Instant::now();
    run_peak(iters)?;
    Some((iters * PEAK_INSTRUCTIONS) as f64 / t.elapsed().as_secs_f64())
}

/// Instructions per second of `MIX` (0.1-0.2 s on the project's VM).
fn mix_rate() -> Option<f64> {
    let iters: u64 = 10_000_000;
    let mut buf = Aligned([1.0f64; 128]);
    let t = Instant::now();
    run_mix(iters, &mut buf)?;
    let r = (iters * MIX_INSTRUCTIONS) as f64 / t.elapsed().as_secs_f64();
    std::hint::black_box(&buf);
    Some(r)
}

/// `MIX`'s memory: 32-byte aligned for its aligned store (`vmovapd`, as the force pass's
/// stores to its aligned lanes on the stack).
#[repr(align(32))]
struct Aligned([f64; 128]);

/// One add to each of `PEAK`'s four chains.
#[cfg(target_arch = "x86_64")]
macro_rules! four_adds {
    () => {
        concat!(
            "add {a}, 1\n",
            "add {b}, 1\n",
            "add {c}, 1\n",
            "add {d}, 1\n"
        )
    };
}

/// `PEAK`'s loop body, one instruction a line; the loop's label is added before it.
#[cfg(target_arch = "x86_64")]
macro_rules! peak_body {
    () => {
        concat!(
            four_adds!(),
            four_adds!(),
            four_adds!(),
            four_adds!(),
            "dec {n}\n",
            "jnz 2b\n",
        )
    };
}

/// `MIX`'s loop body (Intel syntax), one instruction a line. The vector registers 8-11 hold
/// constants that nothing in the loop writes, so no instruction waits on another; loads read
/// `buf[64..]`, stores write `buf[16..40]`, apart, so that no load waits on a store.
#[cfg(target_arch = "x86_64")]
macro_rules! mix_body {
    () => {
        concat!(
            // 18 loads: scalar and 256-bit moves, broadcasts, arithmetic with a memory operand.
            "mov {a}, qword ptr [{p}+512]\n",
            "mov {b}, qword ptr [{p}+520]\n",
            "mov {c}, qword ptr [{p}+528]\n",
            "mov {d}, qword ptr [{p}+536]\n",
            "vmovupd ymm0, ymmword ptr [{p}+544]\n",
            "vmovupd ymm1, ymmword ptr [{p}+576]\n",
            "vmovupd ymm2, ymmword ptr [{p}+608]\n",
            "vmovsd xmm3, qword ptr [{p}+640]\n",
            "vmovsd xmm4, qword ptr [{p}+648]\n",
            "vbroadcastsd ymm5, qword ptr [{p}+656]\n",
            "vaddsd xmm6, xmm8, qword ptr [{p}+664]\n",
            "vaddpd ymm7, ymm9, ymmword ptr [{p}+672]\n",
            "vsubpd ymm12, ymm10, ymmword ptr [{p}+704]\n",
            "vsubsd xmm13, xmm11, qword ptr [{p}+736]\n",
            "vmulpd ymm14, ymm8, ymmword ptr [{p}+768]\n",
            "vpermpd ymm15, ymmword ptr [{p}+800], 27\n",
            "vmulsd xmm0, xmm9, qword ptr [{p}+832]\n",
            "vmovddup ymm1, ymmword ptr [{p}+864]\n",
            // 9 stores.
            "vmovupd ymmword ptr [{p}+128], ymm8\n",
            "vmovupd ymmword ptr [{p}+160], ymm9\n",
            "vmovupd ymmword ptr [{p}+192], ymm10\n",
            "vmovupd ymmword ptr [{p}+224], ymm11\n",
            "vmovsd qword ptr [{p}+256], xmm8\n",
            "vmovsd qword ptr [{p}+264], xmm9\n",
            "mov qword ptr [{p}+272], {e}\n",
            "mov qword ptr [{p}+280], {f}\n",
            "vmovapd ymmword ptr [{p}+288], ymm10\n",
            // 19 on registers, the loop's branch included.
            "vmulpd ymm2, ymm8, ymm9\n",
            "vmulpd ymm3, ymm9, ymm10\n",
            "vmulpd ymm4, ymm10, ymm11\n",
            "vmulpd ymm5, ymm11, ymm8\n",
            "lea {g}, [{p}+{e}*8]\n",
            "lea {h}, [{p}+{f}*8]\n",
            "add {e}, 1\n",
            "add {f}, 1\n",
            "vblendpd ymm6, ymm8, ymm9, 5\n",
            "vaddpd ymm7, ymm10, ymm11\n",
            "vshufpd ymm12, ymm8, ymm10, 5\n",
            "cmp {a}, {b}\n",
            "vsubpd ymm13, ymm9, ymm11\n",
            "vaddsd xmm14, xmm8, xmm10\n",
            "vmulsd xmm15, xmm9, xmm11\n",
            "vxorpd ymm0, ymm0, ymm0\n",
            "mov {g}, {c}\n",
            "dec {n}\n",
            "jnz 2b\n",
        )
    };
}

#[cfg(target_arch = "x86_64")]
fn run_peak(iters: u64) -> Option<()> {
    // SAFETY: registers only, all of them declared; the loop ends when `n` reaches zero.
    unsafe {
        std::arch::asm!(
            "2:",
            peak_body!(),
            n = inout(reg) iters.max(1) => _,
            a = out(reg) _, b = out(reg) _, c = out(reg) _, d = out(reg) _,
            options(nostack),
        );
    }
    Some(())
}

#[cfg(target_arch = "x86_64")]
fn run_mix(iters: u64, buf: &mut Aligned) -> Option<()> {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return None;
    }
    let p = buf.0.as_mut_ptr();
    // SAFETY: the CPU has AVX2 (checked above); every address is inside `buf` (1024 bytes:
    // the highest is p + 864 + 32), and the aligned store's, p + 288, is 32-byte aligned as
    // `buf` is; every register written is declared.
    unsafe {
        std::arch::asm!(
            "vbroadcastsd ymm8, qword ptr [{p}]",
            "vbroadcastsd ymm9, qword ptr [{p}+8]",
            "vbroadcastsd ymm10, qword ptr [{p}+16]",
            "vbroadcastsd ymm11, qword ptr [{p}+24]",
            "2:",
            mix_body!(),
            n = inout(reg) iters.max(1) => _,
            p = in(reg) p,
            a = out(reg) _, b = out(reg) _, c = out(reg) _, d = out(reg) _,
            e = inout(reg) 0u64 => _, f = inout(reg) 0u64 => _,
            g = out(reg) _, h = out(reg) _,
            out("ymm0") _, out("ymm1") _, out("ymm2") _, out("ymm3") _,
            out("ymm4") _, out("ymm5") _, out("ymm6") _, out("ymm7") _,
            out("ymm8") _, out("ymm9") _, out("ymm10") _, out("ymm11") _,
            out("ymm12") _, out("ymm13") _, out("ymm14") _, out("ymm15") _,
            options(nostack),
        );
    }
    Some(())
}

#[cfg(not(target_arch = "x86_64"))]
fn run_peak(_: u64) -> Option<()> {
    None
}

#[cfg(not(target_arch = "x86_64"))]
fn run_mix(_: u64, _: &mut Aligned) -> Option<()> {
    None
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// The instructions of a loop body as written: its lines, less the comments.
    fn count(body: &str) -> u64 {
        body.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with("//"))
            .count() as u64
    }

    #[test]
    fn the_counts_per_iteration_are_those_of_the_loops_as_written() {
        assert_eq!(count(peak_body!()), PEAK_INSTRUCTIONS);
        assert_eq!(count(mix_body!()), MIX_INSTRUCTIONS);
    }

    #[test]
    fn the_mix_has_the_force_pass_s_shares_of_loads_and_stores() {
        // Intel syntax: a store's destination, the first operand, is memory.
        let (mut loads, mut stores) = (0, 0);
        for l in mix_body!().lines() {
            let dest = l.split(',').next().unwrap_or("");
            if dest.contains('[') {
                stores += 1;
            } else if l.contains('[') && !l.starts_with("lea") {
                loads += 1;
            }
        }
        // Measured in the force pass: loads 35 %, stores 20 % (tools/instruction_mix.py --forms).
        assert_eq!((loads, stores), (18, 9));
    }

    #[test]
    fn both_loops_run_where_the_cpu_has_avx2() {
        let r = measure();
        if std::arch::is_x86_feature_detected!("avx2") {
            let r = r.expect("the loops run on an AVX2 CPU");
            assert!(r.peak.is_finite() && r.peak > 0.0, "{r:?}");
            assert!(r.mix.is_finite() && r.mix > 0.0, "{r:?}");
        } else {
            assert_eq!(r, None);
        }
    }
}
