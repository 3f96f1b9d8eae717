use clap::Parser;

/// Counts heap use, so `cesta bench` can report each run's peak memory.
#[global_allocator]
static ALLOCATOR: cesta::bench::CountingAllocator = cesta::bench::CountingAllocator;

fn main() {
    // Output piped into `head` and the like: end quietly when the reader goes away, as command-line
    // tools do, instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cesta::bench::tune_allocator();
    let cli = cesta::cli::Cli::parse();
    std::process::exit(cesta::cli::run(cli));
}
