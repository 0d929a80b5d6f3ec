//! docs/keys.md, the table of every scenario key: `cargo run -p sandbag --example keys_doc >
//! docs/keys.md` after a key is added or changed (a test says when it is stale).

fn main() {
    let defaults: toml::Table =
        toml::from_str(&sandbag::setup::scenario::Scenario::paper().to_toml())
            .expect("the scenario's TOML reads back");
    print!("{}", sandbag::setup::keys::markdown(&defaults));
}
