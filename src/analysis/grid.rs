//! The experiment grid: `--vary key=v1,v2,…` flags, their Cartesian
//! product, and `key=v,key=v` setting lists (`compare --a/--b`).
//!
//! Every key and value goes through [`Settings::set`] when it is parsed,
//! so a typo is an error before anything renders, with the same message as
//! in a scene file.

use std::fmt;

use crate::Error;
use crate::render::Settings;

/// Keys `--vary` refuses, with the flag that does the job.
const NOT_VARIED: &[(&str, &str)] = &[
    ("spp", "--spp"),
    ("seed", "--repeat"),
    ("time_limit", "--time-limits"),
];

/// One `--vary key=v1,v2,…`: a setting and the values it takes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Vary {
    /// The setting key.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<String>,
}

/// Checks `key = value` by setting it on default settings.
fn check_setting(key: &str, value: &str) -> Result<(), Error> {
    Settings::default()
        .set(key, value)
        .map_err(|e| Error::Invalid(e.to_string()))
}

impl Vary {
    /// Parses `key=v1,v2,…`. Values are split on `|` when the text has
    /// one (for values that contain commas, e.g. `crop`), on `,` otherwise.
    pub fn parse(text: &str) -> Result<Vary, Error> {
        let (key, list) = text
            .split_once('=')
            .ok_or_else(|| Error::Invalid(format!("--vary {text}: expected key=v1,v2,…")))?;
        let key = key.trim();
        if let Some((_, flag)) = NOT_VARIED.iter().find(|(k, _)| *k == key) {
            return Err(Error::Invalid(format!(
                "--vary {key}: use {flag} for this setting"
            )));
        }
        let separator = if list.contains('|') { '|' } else { ',' };
        let values: Vec<String> = list
            .split(separator)
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect();
        if values.is_empty() {
            return Err(Error::Invalid(format!("--vary {text}: no values")));
        }
        for v in &values {
            check_setting(key, v)?;
        }
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// One point of the grid: a value for every varied key.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Combination {
    /// `(key, value)` in the order of the `--vary` flags.
    pub pairs: Vec<(String, String)>,
}

impl Combination {
    /// `key=value key=value`, or `base` when nothing is varied.
    pub fn label(&self) -> String {
        if self.pairs.is_empty() {
            return "base".into();
        }
        let parts: Vec<String> = self.pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
        parts.join(" ")
    }
}

impl fmt::Display for Combination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

/// Every combination of `varies` (the first flag varies slowest); one
/// empty combination when there are none. Fails on a key given twice.
pub fn combinations(varies: &[Vary]) -> Result<Vec<Combination>, Error> {
    for (i, v) in varies.iter().enumerate() {
        if varies[..i].iter().any(|w| w.key == v.key) {
            return Err(Error::Invalid(format!(
                "--vary {}: the key is varied twice",
                v.key
            )));
        }
    }
    let mut grid = vec![Combination::default()];
    for v in varies {
        grid = grid
            .into_iter()
            .flat_map(|c| {
                v.values.iter().map(move |value| {
                    let mut next = c.clone();
                    next.pairs.push((v.key.clone(), value.clone()));
                    next
                })
            })
            .collect();
    }
    Ok(grid)
}

/// Parses `key=v,key=v` into checked pairs. A comma starts a new pair only
/// when the text after it has a `=`, so `resolution=64,64,accel=bvh` is
/// two pairs.
pub fn parse_pairs(text: &str) -> Result<Vec<(String, String)>, Error> {
    let mut pairs: Vec<(String, String)> = Vec::new();
    for piece in text.split(',') {
        match piece.split_once('=') {
            Some((k, v)) => pairs.push((k.trim().to_string(), v.trim().to_string())),
            None => match pairs.last_mut() {
                Some((_, v)) => {
                    v.push(',');
                    v.push_str(piece.trim());
                }
                None if piece.trim().is_empty() => {}
                None => {
                    return Err(Error::Invalid(format!(
                        "\"{text}\": expected key=value[,key=value…]"
                    )));
                }
            },
        }
    }
    for (k, v) in &pairs {
        check_setting(k, v)?;
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_the_cartesian_product() {
        let a = Vary::parse("sampler=independent,qmc").unwrap();
        let b = Vary::parse("rr=off, on").unwrap();
        let grid = combinations(&[a, b]).unwrap();
        let labels: Vec<String> = grid.iter().map(Combination::label).collect();
        assert_eq!(
            labels,
            [
                "sampler=independent rr=off",
                "sampler=independent rr=on",
                "sampler=qmc rr=off",
                "sampler=qmc rr=on"
            ]
        );
        assert_eq!(combinations(&[]).unwrap()[0].label(), "base");
    }

    #[test]
    fn bad_keys_and_values_are_errors() {
        for text in [
            "sampler=sobol9",
            "colour=red",
            "sampler",
            "spp=1,2",
            "seed=1",
            "rr=",
        ] {
            assert!(Vary::parse(text).is_err(), "{text}");
        }
        let twice = [
            Vary::parse("rr=on").unwrap(),
            Vary::parse("rr=off").unwrap(),
        ];
        assert!(combinations(&twice).is_err());
        let crops = Vary::parse("crop=0,0,8,8|8,8,16,16").unwrap();
        assert_eq!(crops.values, ["0,0,8,8", "8,8,16,16"]);
    }

    #[test]
    fn pairs_keep_commas_inside_values() {
        let pairs = parse_pairs("resolution=64,64,accel=bvh").unwrap();
        assert_eq!(
            pairs,
            [
                ("resolution".to_string(), "64,64".to_string()),
                ("accel".to_string(), "bvh".to_string())
            ]
        );
        assert!(parse_pairs("accel").is_err());
        assert!(parse_pairs("accel=quantum").is_err());
        assert!(parse_pairs("").unwrap().is_empty());
    }
}
