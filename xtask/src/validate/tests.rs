//! The command line of `cargo xtask validate` (the matrix itself is tested in
//! crates/validate/tests; the output discipline in xtask/tests/validate_cli.rs and bad_inputs.rs).

use super::*;
use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    cmd: Top,
}

#[derive(clap::Subcommand)]
enum Top {
    Validate(Args),
}

fn parse(args: &[&str]) -> Result<Args, clap::Error> {
    let mut v = vec!["x", "validate"];
    v.extend_from_slice(args);
    Cli::try_parse_from(v).map(|c| match c.cmd {
        Top::Validate(a) => a,
    })
}

#[test]
fn command_line() {
    let a = parse(&["my.toml", "--shard", "2/4", "--out", "o"]).unwrap();
    assert!(a.cmd.is_none());
    assert_eq!(a.run.spec.as_deref(), Some(Path::new("my.toml")));
    assert_eq!(a.run.shard, Some(Shard { k: 2, n: 4 }));
    let a = parse(&["--quick"]).unwrap();
    assert!(a.run.quick && a.run.spec.is_none());
    assert_eq!(a.run.out, Path::new("results/validate"));
    let a = parse(&["merge", "a", "b", "--out", "m"]).unwrap();
    match a.cmd {
        Some(Cmd::Merge(m)) => {
            assert_eq!(m.dirs, vec![PathBuf::from("a"), PathBuf::from("b")]);
            assert_eq!(m.out, Path::new("m"));
        }
        None => panic!("merge not parsed"),
    }
    assert!(parse(&["merge", "a"]).is_err(), "merge needs --out");
    assert!(
        parse(&["merge", "--out", "m"]).is_err(),
        "merge needs a directory"
    );
    assert!(parse(&["--shard", "5/4"]).is_err());
    assert!(parse(&["--shard", "0/4"]).is_err());
    assert!(parse(&["x.toml", "--quick"]).is_err());
    // The output directory writes the manifest under the name the merge reads.
    assert_eq!(MANIFEST, manifest::MANIFEST_FILE);
}
