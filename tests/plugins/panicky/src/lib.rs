//! Test fixture: a plugin whose filter panics, to prove the host survives,
//! and one that waits, to prove the host can stop it.
//!
//! `test.panic` panics when the image's first sample is at full scale (a
//! white top-left pixel) or when `always=true`; otherwise it returns the
//! document unchanged. `test.abort` aborts the process on the same
//! condition (no unwinding: only a worker process survives it);
//! `test.segv` writes through a null pointer on the same condition;
//! `test.alloc` allocates and touches `megabytes` of memory. `test.wait` returns it unchanged after `seconds`,
//! or fails as cancelled as soon as the host asks it to stop.

use restyle_sdk::{
    Document, Error, FilterDescriptor, Host, Level, ParamSpec, Params, Pixels, Plugin,
};

/// The fixture plugin.
#[derive(Default)]
pub struct Panicky;

impl Plugin for Panicky {
    fn filters(&self) -> Vec<FilterDescriptor> {
        vec![
            FilterDescriptor::new(
                "test.panic",
                "Panic on white",
                "Panics when the top-left sample is at full scale (test fixture).",
            )
            .param(ParamSpec::bool("always", "Always panic", false)),
            FilterDescriptor::new(
                "test.wait",
                "Wait",
                "Waits, checking for cancellation every 10 ms (test fixture).",
            )
            .param(ParamSpec::float("seconds", "How long", 30.0, 0.0, 600.0)),
            FilterDescriptor::new(
                "test.abort",
                "Abort on white",
                "Aborts the process when the top-left sample is at full scale (test fixture).",
            )
            .param(ParamSpec::bool("always", "Always abort", false)),
            FilterDescriptor::new(
                "test.segv",
                "Segfault on white",
                "Dereferences a null pointer when the top-left sample is at full scale (test fixture).",
            ),
            FilterDescriptor::new(
                "test.alloc",
                "Allocate",
                "Allocates and touches memory, then returns the document (test fixture).",
            )
            .param(ParamSpec::float("megabytes", "How much", 64.0, 0.0, 1.0e7)),
        ]
    }

    fn apply(
        &self,
        filter: &str,
        doc: Document,
        params: &Params,
        host: &Host<'_>,
    ) -> Result<Document, Error> {
        if filter == "test.wait" {
            host.log(Level::Info, "waiting");
            let until = std::time::Instant::now()
                + std::time::Duration::from_secs_f64(params.f64("seconds").unwrap_or(30.0));
            while std::time::Instant::now() < until {
                host.check_cancelled()?;
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            return Ok(doc);
        }
        if filter == "test.alloc" {
            let bytes = (params.f64("megabytes").unwrap_or(64.0) * 1048576.0) as usize;
            let block = vec![1u8; bytes];
            host.log(
                Level::Info,
                &format!("allocated {}", block.iter().step_by(4096).count()),
            );
            return Ok(doc);
        }
        let white = match doc.image.pixels() {
            Pixels::U8(v) => v.first() == Some(&u8::MAX),
            Pixels::U16(v) => v.first() == Some(&u16::MAX),
        };
        if filter == "test.segv" {
            if white {
                null_write();
            }
            return Ok(doc);
        }
        if filter == "test.abort" {
            if white || params.bool("always") == Some(true) {
                std::process::abort();
            }
            return Ok(doc);
        }
        if white || params.bool("always") == Some(true) {
            panic!("test.panic was asked to panic");
        }
        Ok(doc)
    }
}

/// What a buggy plugin does: write through a null pointer (SIGSEGV). Only
/// this fixture may: it exists to prove the host survives it.
#[allow(unsafe_code)]
fn null_write() {
    let p = std::hint::black_box(std::ptr::null_mut::<u8>());
    // SAFETY: none — the crash is the point.
    unsafe { p.write_volatile(1) };
}

restyle_sdk::export_plugin!(Panicky);
