//! Any bytes as a checkpoint: a clear error or a checkpoint, never a panic. Each input is
//! also tried with its length and checksum fields fixed up, so that mutations get past the
//! checksum into the decoder itself.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sandbag::run::checkpoint::decode(data);
    // Header: magic (12), format (4), payload length (8), FNV-1a of the payload (8).
    if data.len() >= 32 {
        let mut fixed = data.to_vec();
        let len = (data.len() - 32) as u64;
        fixed[16..24].copy_from_slice(&len.to_le_bytes());
        let sum = sandbag::files::fnv1a(&data[32..]);
        fixed[24..32].copy_from_slice(&sum.to_le_bytes());
        let _ = sandbag::run::checkpoint::decode(&fixed);
    }
});
