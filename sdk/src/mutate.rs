//! Bounded fuzzing for the text parsers of every crate (curves files,
//! templates, rules, pipelines): a fixed-seed mutator that breaks real
//! files the ways files get broken — truncation, flipped and inserted
//! bytes, numbers swapped for extremes, duplicated chunks — and a driver
//! that asserts each parse returns (`Ok` or a clean `Err`) without a panic.
//! `RESTYLE_FUZZ_CASES` sets the number of cases (default 1500 per test).
//! Not part of the plugin API.

use std::time::{Duration, Instant};

/// xorshift64*: deterministic, no dependency.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn bits(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// A number in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.bits() % n.max(1) as u64) as usize
    }
}

const EXTREMES: &[&str] = &[
    "1e308",
    "-1e308",
    "1e999",
    "NaN",
    "-0",
    "1e-320",
    "18446744073709551616",
    "\"\"",
    "null",
    "[]",
    "{}",
    "true",
    "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
    "\"\u{feff}\"",
];

/// One to four mutations of `seed`.
pub fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        if v.is_empty() {
            break;
        }
        let at = rng.below(v.len());
        match rng.below(6) {
            0 => v.truncate(at),
            1 => v[at] = rng.bits() as u8,
            2 => v.insert(at, b"{}[],:\"0123456789.e-"[rng.below(20)]),
            3 => {
                // Replace the number starting near `at` with an extreme.
                let start = (at..v.len()).find(|&i| v[i].is_ascii_digit()).unwrap_or(at);
                let end = (start..v.len())
                    .find(|&i| !(v[i].is_ascii_digit() || v[i] == b'.'))
                    .unwrap_or(v.len());
                let x = EXTREMES[rng.below(EXTREMES.len())].as_bytes();
                v.splice(start..end, x.iter().copied());
            }
            4 => {
                let len = rng.below(64).min(v.len() - at);
                let chunk = v[at..at + len].to_vec();
                let to = rng.below(v.len());
                v.splice(to..to, chunk);
            }
            _ => v
                .drain(at..(at + rng.below(32)).min(v.len()))
                .for_each(drop),
        }
    }
    v
}

/// Cases per test (`RESTYLE_FUZZ_CASES`, default 1500).
pub fn cases() -> usize {
    std::env::var("RESTYLE_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500)
}

/// [`fuzz`] on raw bytes (image readers).
pub fn fuzz_bytes(name: &str, seeds: &[Vec<u8>], parse: impl Fn(&[u8])) {
    let mut rng = Rng(0xB17E_0000 ^ name.len() as u64);
    for k in 0..cases() {
        let bytes = mutate(&mut rng, &seeds[k % seeds.len()]);
        let t = Instant::now();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&bytes)));
        assert!(
            r.is_ok(),
            "{name}: case {k} panicked ({} bytes)",
            bytes.len()
        );
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "{name}: case {k} took {:?}",
            t.elapsed()
        );
    }
}

/// Run `parse` on mutations of `seeds`; panics (failing the test) if one
/// panics or takes more than 10 s (a hang, not a speed check).
pub fn fuzz(name: &str, seeds: &[String], parse: impl Fn(&str)) {
    let mut rng = Rng(0x5EED_0000 ^ name.len() as u64);
    let mut slowest = Duration::ZERO;
    for k in 0..cases() {
        let seed = seeds[k % seeds.len()].as_bytes();
        let bytes = mutate(&mut rng, seed);
        let text = String::from_utf8_lossy(&bytes);
        let t = Instant::now();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&text)));
        slowest = slowest.max(t.elapsed());
        assert!(r.is_ok(), "{name}: case {k} panicked on:\n{text}");
    }
    // Not a timing assertion on the code's speed: a hang shows as minutes.
    assert!(
        slowest < Duration::from_secs(10),
        "{name}: a case took {slowest:?}"
    );
}
