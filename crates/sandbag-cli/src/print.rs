//! Printing that cannot panic: `println!` panics when stdout is a pipe its reader closed
//! (`sandbag show | head -1`), and `eprintln!` when stderr is. A closed stdout ends the
//! command quietly with exit 0, as Unix filters do, and another failure (a full disk) with
//! exit 1 and the reason; a closed stderr is ignored, so that a run whose log reader went away
//! still finishes its folder.

/// A line to stdout (as `println!`).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::print::out(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// Text to stdout (as `print!`).
macro_rules! out {
    ($($t:tt)*) => {
        $crate::print::out(format_args!($($t)*))
    };
}

/// A line to stderr (as `eprintln!`).
macro_rules! errln {
    ($($t:tt)*) => {
        $crate::print::err(format_args!("{}\n", format_args!($($t)*)))
    };
}

pub fn out(a: std::fmt::Arguments) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_fmt(a).and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        err(format_args!("error: writing to stdout: {e}\n"));
        std::process::exit(1);
    }
}

pub fn err(a: std::fmt::Arguments) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_fmt(a);
}
