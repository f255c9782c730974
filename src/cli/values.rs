//! The parsers of typed option values (clap `value_parser`s). A refusal's message does not
//! name the option: clap's own line does (`invalid value '6..3' for '--seeds <A..B>': ...`).

use crate::input::fields::Axis;
use std::ops::RangeInclusive;

/// The most seeds one `--seeds A..B` may name (runs per scene; stated in the help).
pub const MAX_SEEDS: u64 = 100_000;

/// `--seeds A..B` (inclusive; `A..=B` too) or one seed `A`, at most [`MAX_SEEDS`] of them.
pub fn seed_range(text: &str) -> Result<RangeInclusive<u64>, String> {
    let seed = |part: &str| {
        part.trim().parse::<u64>().map_err(|_| {
            format!(
                "expected A..B (inclusive, A <= B) or a single seed; `{}` is not a seed \
                 (a whole number from 0 to {})",
                part.trim(),
                u64::MAX
            )
        })
    };
    let (first, last) = match text.split_once("..") {
        Some((a, b)) => (seed(a)?, seed(b.strip_prefix('=').unwrap_or(b))?),
        None => {
            let a = seed(text)?;
            (a, a)
        }
    };
    if first > last {
        return Err(format!(
            "expected A..B (inclusive, A <= B) or a single seed; {first} is above {last}"
        ));
    }
    let count = u128::from(last - first) + 1;
    if count > u128::from(MAX_SEEDS) {
        return Err(format!(
            "{count} seeds; at most {MAX_SEEDS} (one run per scene and seed)"
        ));
    }
    Ok(first..=last)
}

/// `--jobs J`: runs at a time, at least 1 (more than the cores is brought down to them when
/// the ensemble starts, [`crate::cli`]).
pub fn jobs(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(0) => Err("0 runs at a time would never start one: at least 1".into()),
        Ok(j) => Ok(j),
        Err(_) => Err(format!(
            "`{}` is not a number of runs at a time (a whole number >= 1)",
            text.trim()
        )),
    }
}

/// `--checkpoint-interval S`: a wall-clock time in seconds, finite and `>= 0`.
pub fn wall_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("`{}` is not a time >= 0 (s)", text.trim())),
    }
}

/// `--set FIELD=V1,V2,...`: a swept field and its values, split on the commas outside
/// brackets (see [`crate::input::fields::parse_set`]).
pub fn axis(text: &str) -> Result<Axis, String> {
    crate::input::fields::parse_set(text)
}

/// `--rung FIELD=VALUE,...`: a rung of one's own, as written and as its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RungText {
    /// The text as given (the rung's name is made from it).
    pub text: String,
    /// Each `(field, value)`, in order.
    pub settings: Vec<(String, String)>,
}

/// `--rung FIELD=VALUE,...`, split on the commas outside brackets (see
/// [`crate::studies::accuracy::parse_rung`]). Whether the fields are solver settings is
/// known only against the scene, when the ladder is built.
pub fn rung(text: &str) -> Result<RungText, String> {
    Ok(RungText {
        text: text.to_string(),
        settings: crate::studies::accuracy::parse_rung(text)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_ranges_are_inclusive_and_a_single_seed_is_one() {
        assert_eq!(seed_range("3..6").unwrap(), 3..=6);
        assert_eq!(seed_range(" 3 ..= 6").unwrap(), 3..=6);
        assert_eq!(seed_range("7").unwrap(), 7..=7);
        assert_eq!(seed_range("0..99999").unwrap().count(), 100_000);
        let top = u64::MAX;
        assert_eq!(seed_range(&format!("{top}..{top}")).unwrap(), top..=top);
    }

    #[test]
    fn huge_ranges_are_refused_naming_the_limit() {
        for text in [
            "1..18446744073709551615",
            "0..18446744073709551615",
            "0..100000",
        ] {
            let e = seed_range(text).unwrap_err();
            assert!(e.contains("at most 100000"), "{text}: {e}");
        }
        assert!(seed_range("0..18446744073709551615")
            .unwrap_err()
            .starts_with("18446744073709551616 seeds"));
        let e = seed_range("1..18446744073709551616").unwrap_err();
        assert!(e.contains("`18446744073709551616` is not a seed"), "{e}");
    }

    #[test]
    fn reversed_and_malformed_ranges_are_refused() {
        let e = seed_range("6..3").unwrap_err();
        assert!(e.contains("A <= B") && e.contains("6 is above 3"), "{e}");
        for text in ["x..3", "3..", "..3", "", "-1..2", "1...2"] {
            assert!(seed_range(text).unwrap_err().contains("A..B"), "{text}");
        }
    }

    #[test]
    fn a_tuple_field_can_be_swept() {
        let a = axis("discs.number_ratio=(10,7),(1,1)").unwrap();
        assert_eq!(a.values, ["(10,7)", "(1,1)"]);
        assert!(axis("intruder.width=2.5,,3").unwrap_err().contains("empty"));
        assert!(axis("intruder.width=").is_err());
    }

    #[test]
    fn rungs_split_on_commas_outside_brackets_and_refuse_empty_settings() {
        let r = rung("sleep_velocity=1, solver.sleep_time=0.005").unwrap();
        assert_eq!(r.text, "sleep_velocity=1, solver.sleep_time=0.005");
        assert_eq!(
            r.settings,
            [
                ("sleep_velocity".to_string(), "1".to_string()),
                ("solver.sleep_time".into(), "0.005".into())
            ]
        );
        let r = rung("a=(1,2),b=[3,4]").unwrap();
        assert_eq!(r.settings[0].1, "(1,2)");
        assert_eq!(r.settings[1].1, "[3,4]");
        for bad in [
            "sleep_time",
            "sleep_time=",
            "=1",
            "dt=1,,iterations=2",
            "dt=1,",
        ] {
            let e = rung(bad).unwrap_err();
            assert!(e.contains("is not field=value"), "{bad}: {e}");
        }
        assert!(rung("a=(1,2").unwrap_err().contains("never closed"));
    }

    #[test]
    fn the_help_states_the_limit_of_seeds() {
        use clap::CommandFactory;
        let mut cli = super::super::Cli::command();
        for name in ["run", "sweep"] {
            let sub = cli.find_subcommand_mut(name).unwrap();
            let seeds = sub.get_arguments().find(|a| a.get_id() == "seeds").unwrap();
            let help = seeds.get_help().unwrap().to_string();
            assert!(help.contains(&MAX_SEEDS.to_string()), "{name}: {help}");
        }
    }
}
