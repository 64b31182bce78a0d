//! `cosim-host`: serves one FMU to the master that started it (fd 3: the socket, fd 4: the call
//! page). `cosim run` starts itself as `cosim host` instead; this executable is for masters
//! that are not the `cosim` binary (a benchmark, a Python process).

fn main() -> std::process::ExitCode {
    match cosim_host::serve_inherited() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cosim-host: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
