//! L-systems (book ch. 10; Prusinkiewicz & Lindenmayer, *The Algorithmic Beauty of
//! Plants*): a string rewritten in parallel by rules, `n` times, then read by a turtle
//! ([`super::turtle`]). Bracketed D0L systems have one rule per symbol; stochastic ones
//! choose among weighted rules with a seeded generator, so the same seed always grows the
//! same plant. Symbols without a rule are copied unchanged.
//!
//! In strict mode every symbol of the axiom and the rule bodies must have a rule or be one
//! of the turtle's commands ([`TURTLE_SYMBOLS`]); anything else is a typed error, which
//! catches typos such as a rule body using `f` for `F`.

use limner_engine::error::{LimnerError, Result};

/// The symbols the turtle interprets (see [`super::turtle::Turtle`]).
pub const TURTLE_SYMBOLS: &str = "FfG+-&^\\/|[]!'";

/// The longest string `expand` builds (characters): once a step has produced more, the
/// rewriting stops, so a component asking for too many iterations costs memory in the tens
/// of megabytes, not gigabytes.
pub const MAX_LENGTH: usize = 1 << 24;

/// One production: replaces its symbol by `body`, chosen with probability proportional to
/// `weight` among the symbol's rules.
#[derive(Debug, Clone, PartialEq)]
struct Production {
    body: Vec<char>,
    weight: f64,
}

/// An L-system: an axiom and productions. In a [`super::live::LSystemModel`] component it
/// is grown and drawn by the Modeling stage.
#[derive(Debug, Clone, PartialEq)]
pub struct LSystem {
    axiom: Vec<char>,
    /// Per symbol, its productions (one for D0L systems); sorted by symbol.
    rules: Vec<(char, Vec<Production>)>,
    seed: u64,
    strict: bool,
}

/// Brackets balance and never close before they open.
fn check_brackets(text: &[char], place: &str) -> Result<()> {
    let mut depth = 0i64;
    for (i, &c) in text.iter().enumerate() {
        match c {
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth < 0 {
                    return Err(LimnerError::InvalidParameter {
                        name: "L-system brackets",
                        value: format!("']' at {i} in {place} closes nothing"),
                        expected: "balanced [ and ]",
                    });
                }
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err(LimnerError::InvalidParameter {
            name: "L-system brackets",
            value: format!("{depth} '[' left open in {place}"),
            expected: "balanced [ and ]",
        });
    }
    Ok(())
}

impl LSystem {
    /// A bracketed D0L system: one rule per symbol (a second rule for the same symbol is
    /// an error; use [`LSystem::stochastic`]), brackets balanced in the axiom and every
    /// body, an axiom that is not empty.
    pub fn new(axiom: &str, rules: &[(char, &str)]) -> Result<LSystem> {
        let weighted: Vec<(char, &str, f32)> = rules.iter().map(|&(c, b)| (c, b, 1.0)).collect();
        let mut seen = std::collections::BTreeSet::new();
        for &(c, _) in rules {
            if !seen.insert(c) {
                return Err(LimnerError::InvalidParameter {
                    name: "L-system rules",
                    value: format!("two rules for {c:?}"),
                    expected: "one rule per symbol in a D0L system (LSystem::stochastic takes several)",
                });
            }
        }
        Self::stochastic(axiom, &weighted, 0)
    }

    /// A stochastic L-system: each `(symbol, body, weight)` is one choice for its symbol,
    /// taken with probability `weight / Σ weights of the symbol` (weights finite and > 0),
    /// from a generator seeded by `seed` at the start of every [`LSystem::expand`].
    pub fn stochastic(axiom: &str, rules: &[(char, &str, f32)], seed: u64) -> Result<LSystem> {
        let axiom: Vec<char> = axiom.chars().collect();
        if axiom.is_empty() {
            return Err(LimnerError::InvalidParameter {
                name: "axiom",
                value: "\"\"".into(),
                expected: "at least one symbol",
            });
        }
        check_brackets(&axiom, "the axiom")?;
        let mut by_symbol: Vec<(char, Vec<Production>)> = Vec::new();
        for &(symbol, body, weight) in rules {
            if !(weight.is_finite() && weight > 0.0) {
                return Err(LimnerError::InvalidParameter {
                    name: "L-system rule weight",
                    value: format!("{weight} for {symbol:?}"),
                    expected: "finite and > 0",
                });
            }
            let body: Vec<char> = body.chars().collect();
            check_brackets(&body, &format!("the rule for {symbol:?}"))?;
            let production = Production {
                body,
                weight: weight as f64,
            };
            match by_symbol.iter_mut().find(|(c, _)| *c == symbol) {
                Some((_, list)) => list.push(production),
                None => by_symbol.push((symbol, vec![production])),
            }
        }
        by_symbol.sort_by_key(|(c, _)| *c);
        Ok(LSystem {
            axiom,
            rules: by_symbol,
            seed,
            strict: false,
        })
    }

    /// The same system in strict mode: checks now that every symbol of the axiom and of
    /// the rule bodies has a rule or is a turtle command, and fails on the first that is
    /// neither.
    pub fn strict(mut self) -> Result<LSystem> {
        let known = |c: char| TURTLE_SYMBOLS.contains(c) || self.rule(c).is_some();
        let mut places: Vec<(String, &[char])> = vec![("the axiom".into(), &self.axiom)];
        for (c, list) in &self.rules {
            for p in list {
                places.push((format!("the rule for {c:?}"), &p.body));
            }
        }
        for (place, text) in places {
            if let Some(pos) = text.iter().position(|&c| !known(c)) {
                return Err(LimnerError::UnknownSymbol {
                    symbol: text[pos],
                    position: pos,
                    place,
                });
            }
        }
        self.strict = true;
        Ok(self)
    }

    /// Whether the system was checked by [`LSystem::strict`].
    pub fn is_strict(&self) -> bool {
        self.strict
    }

    /// The seed of the stochastic choices.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The same system with another seed.
    pub fn with_seed(mut self, seed: u64) -> LSystem {
        self.seed = seed;
        self
    }

    /// The axiom.
    pub fn axiom(&self) -> String {
        self.axiom.iter().collect()
    }

    fn rule(&self, c: char) -> Option<&[Production]> {
        self.rules
            .binary_search_by_key(&c, |(s, _)| *s)
            .ok()
            .map(|i| self.rules[i].1.as_slice())
    }

    /// The string after `n` parallel rewriting steps (`expand(0)` is the axiom). The
    /// stochastic choices are drawn in string order from the seed, so the result depends
    /// only on the system, its seed and `n`. Growth stops once the string is longer than
    /// [`MAX_LENGTH`] characters.
    pub fn expand(&self, n: u32) -> String {
        let mut rng = SplitMix64(self.seed);
        let mut current = self.axiom.clone();
        for _ in 0..n {
            if current.len() > MAX_LENGTH {
                break;
            }
            let mut next = Vec::with_capacity(current.len() * 2);
            for &c in &current {
                match self.rule(c) {
                    None => next.push(c),
                    Some([only]) => next.extend_from_slice(&only.body),
                    Some(choices) => {
                        let total: f64 = choices.iter().map(|p| p.weight).sum();
                        let mut x = rng.unit() * total;
                        let mut pick = &choices[choices.len() - 1];
                        for p in choices {
                            if x < p.weight {
                                pick = p;
                                break;
                            }
                            x -= p.weight;
                        }
                        next.extend_from_slice(&pick.body);
                    }
                }
            }
            current = next;
        }
        current.into_iter().collect()
    }

    /// Von Koch's curve (the snowflake's edge): axiom `F`, `F → F+F--F+F`, 60°. After `n`
    /// steps it has `4ⁿ` segments and `(7·4ⁿ − 4) / 3` symbols.
    pub fn koch_curve() -> LSystem {
        Self::new("F", &[('F', "F+F--F+F")]).expect("a valid built-in L-system")
    }

    /// Hilbert's space-filling curve: axiom `A`, `A → +BF-AFA-FB+`, `B → -AF+BFB+FA-`, 90°.
    /// After `n` steps: `1 + 10 (4ⁿ − 1) / 3` symbols, `4ⁿ − 1` of them `F`.
    pub fn hilbert_curve() -> LSystem {
        Self::new("A", &[('A', "+BF-AFA-FB+"), ('B', "-AF+BFB+FA-")])
            .expect("a valid built-in L-system")
    }

    /// The fractal plant of ABOP Fig. 1.24 (f): axiom `X`, `X → F+[[X]-X]-F[-X]+X`,
    /// `F → FF`, 25°. After `n` steps: `(17·4ⁿ − 3·2ⁿ − 11) / 3` symbols.
    pub fn fractal_plant() -> LSystem {
        Self::new("X", &[('X', "F+[[X]-X]-F[-X]+X"), ('F', "FF")])
            .expect("a valid built-in L-system")
    }

    /// A stochastic bush (ABOP Fig. 1.27): `F` becomes one of three branchings with
    /// probabilities 1/3 each, 25.7°.
    pub fn stochastic_bush(seed: u64) -> LSystem {
        Self::stochastic(
            "F",
            &[
                ('F', "F[+F]F[-F]F", 1.0),
                ('F', "F[+F]F", 1.0),
                ('F', "F[-F]F", 1.0),
            ],
            seed,
        )
        .expect("a valid built-in L-system")
    }

    /// A 3D tree (ABOP Fig. 2.8 style): branches pitched down with `&`, rolled with `/`,
    /// thinning with `!`; 22.5°.
    pub fn tree_3d() -> LSystem {
        Self::new(
            "A",
            &[
                ('A', "[&FL!A]/////'[&FL!A]///////'[&FL!A]"),
                ('F', "S/////F"),
                ('S', "FL"),
                ('L', "['''^^G]"),
            ],
        )
        .expect("a valid built-in L-system")
    }
}

/// Steele, Lea and Flood's SplitMix64: a small, good, seedable generator (the stochastic
/// choices must not depend on a crate's version).
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_its_reference_sequence() {
        // The reference implementation (Vigna) from seed 0.
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn symbols_without_rules_are_copied() {
        let l = LSystem::new("A+B", &[('A', "AA")]).unwrap();
        assert_eq!(l.expand(2), "AAAA+B");
        assert!(matches!(
            l.clone().strict(),
            Err(LimnerError::UnknownSymbol {
                symbol: 'B',
                position: 2,
                ..
            })
        ));
    }
}
