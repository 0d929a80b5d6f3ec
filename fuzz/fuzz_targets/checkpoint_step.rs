//! Any bytes as a checkpoint, and what decodes is stepped: a state the checks let through must
//! run (on the AVX-512 kernel where the CPU has it, which reads and writes without bounds
//! checks) without a panic or an out-of-bounds access. Inputs get their length and checksum
//! fixed up, as in `checkpoint`, so that mutations reach the state.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 32 {
        return;
    }
    let mut fixed = data.to_vec();
    let len = (data.len() - 32) as u64;
    fixed[16..24].copy_from_slice(&len.to_le_bytes());
    let sum = sandbag::files::fnv1a(&data[32..]);
    fixed[24..32].copy_from_slice(&sum.to_le_bytes());
    if let Ok(mut c) = sandbag::run::checkpoint::decode(&fixed) {
        // A few steps: the force pass, the gather and, past the skin, a rebuild.
        c.drop.world.run(20);
    }
});
