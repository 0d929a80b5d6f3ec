//! Readers never panic, whatever they are given (proptest, as a fuzz stand-in on stable Rust).

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use sandbag::run::checkpoint::decode;
use sandbag::setup::scenario::Scenario;

proptest! {
    // A fixed seed: the same inputs on every run.
    #![proptest_config(ProptestConfig { cases: 3000, rng_seed: RngSeed::Fixed(20261212), ..ProptestConfig::default() })]

    #[test]
    fn checkpoint_decoder_refuses_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400), magic in any::<bool>()) {
        let mut b = bytes;
        if magic {
            let mut m = b"SANDBAG-CKPT\x01\x00\x00\x00".to_vec();
            m.extend_from_slice(&b);
            b = m;
        }
        prop_assert!(decode(&b).is_err());
    }

    #[test]
    fn scenario_parser_never_panics(text in "\\PC{0,200}") {
        let _ = Scenario::from_toml(&text, &Scenario::default());
    }

    #[test]
    fn scenario_parser_never_panics_on_plausible_tables(
        sec in "(bed|run|material|projectile|output|particles|container|x)",
        key in "[a-z_]{1,20}",
        val in "(-?[0-9.e]{1,12}|\"[a-z]{0,8}\"|true|\\[1, 2\\]|\\{a = 1\\})",
    ) {
        let _ = Scenario::from_toml(&format!("[{sec}]\n{key} = {val}\n"), &Scenario::default());
        let _ = Scenario::default().with_sets(&[format!("{sec}.{key}={val}")]);
    }
}

/// The fuzzer's seed checkpoint (`fuzz/corpus/checkpoint/small.bin`) is one this program reads:
/// a seed of an older format would stop every mutation at the version check.
#[test]
fn the_fuzz_seed_checkpoint_is_of_the_current_format() {
    let seed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fuzz/corpus/checkpoint/small.bin"
    );
    let bytes = std::fs::read(seed).unwrap();
    let c = sandbag::run::checkpoint::decode(&bytes).expect("the seed decodes");
    assert!(!c.drop.samples().is_empty());
}
