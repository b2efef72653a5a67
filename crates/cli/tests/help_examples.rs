//! Every command's `--help` ends with examples a user can copy; each parses with the CLI's own
//! parser (arguments and values as the user would type them), so an example cannot go stale.

/// Every subcommand path (`["plan"]`, `["robot", "info"]`, ...) with its `after_help`.
fn leaves(cmd: &clap::Command, path: Vec<String>, out: &mut Vec<(Vec<String>, Option<String>)>) {
    let subs: Vec<&clap::Command> = cmd
        .get_subcommands()
        .filter(|c| c.get_name() != "help")
        .collect();
    if subs.is_empty() {
        out.push((path, cmd.get_after_help().map(|s| s.to_string())));
        return;
    }
    for c in subs {
        let mut p = path.clone();
        p.push(c.get_name().to_string());
        leaves(c, p, out);
    }
}

#[test]
fn every_command_ends_its_help_with_examples_that_parse() {
    let mut all = Vec::new();
    leaves(&tomp_cli::command(), Vec::new(), &mut all);
    assert!(all.len() >= 15, "{} commands", all.len());
    let mut parsed = 0;
    for (path, help) in &all {
        let help = help
            .as_deref()
            .unwrap_or_else(|| panic!("tomp {}: no examples", path.join(" ")));
        assert!(
            help.starts_with("Examples:\n"),
            "tomp {}: {help}",
            path.join(" ")
        );
        let examples: Vec<&str> = help
            .lines()
            .skip(1)
            .filter_map(|l| l.find("tomp ").map(|i| &l[i..]))
            .collect();
        assert!(
            !examples.is_empty(),
            "tomp {}: no example line",
            path.join(" ")
        );
        for e in examples {
            let args: Vec<&str> = e.split_whitespace().collect();
            assert_eq!(
                &args[1..=path.len()],
                path.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
                "{e}"
            );
            if let Err(err) = tomp_cli::command().try_get_matches_from(&args) {
                panic!("example does not parse: {e}\n{err}");
            }
            parsed += 1;
        }
    }
    assert!(parsed >= all.len());
}
