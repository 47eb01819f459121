//! Tests that run the example binaries as a user would: headless, the tools
//! (quality, bench), the viewer under Xvfb, the capture example under
//! RenderDoc (with renderdoc_actions.py replaying the capture), the
//! examples' cameras, and the tools on a disk that fills up. Each test
//! builds the example it runs first (`common::example_binary`), so none
//! runs a stale binary.
//!
//! One binary with a module per file because every test binary links the
//! whole library, about ten seconds each.

#[path = "../common/mod.rs"]
mod common;

mod cli_conventions;
mod conformance_runner;
mod example_cameras;
mod file_writes;
mod headless_example;
mod hostile_inputs;
mod renderdoc_capture;
mod tools_examples;
mod viewer_example;
