//! Any bytes as a checkpoint: a clear error or a checkpoint, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sandbag::checkpoint::decode(data);
});
