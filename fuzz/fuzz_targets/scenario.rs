//! Any text as a scenario file, as `--set` lines and as a study file: errors, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sandbag::setup::scenario::Scenario;
use sandbag::study::spec::StudySpec;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let base = Scenario::default();
    if let Ok(s) = Scenario::from_toml(text, &base) {
        // What parsed must print and parse back to itself.
        assert_eq!(Scenario::from_toml(&s.to_toml(), &base).ok(), Some(s));
    }
    let sets: Vec<String> = text.lines().map(str::to_string).collect();
    let _ = base.with_sets(&sets);
    if let Ok(study) = StudySpec::from_toml(text)
        && sandbag::setup::scenario::PRESETS.contains(&study.base.as_str())
    {
        let _ = study.expand(std::path::Path::new("."));
    }
});
