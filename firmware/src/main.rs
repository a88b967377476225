//! formctl's firmware: one robot's formation controller on a Cortex-M4F.
//!
//! It serves the formctl-wire protocol (docs/wire.md) on UART0 of QEMU's
//! `mps2-an386` (Arm's CMSDK APB UART at `0x4000_4000`): every frame it
//! reads goes to [`formctl_wire::Server`], which runs `formctl-core` (the
//! law, the hold compensation, the saturation, the unicycle mapping and
//! limits) and keeps the robot's trackers of `alphahat_ij`; the answer goes
//! back on the UART. Nothing is allocated; bad frames are answered and
//! counted, never fatal.
//!
//! * Waiting for a byte: `wfi` with interrupts masked (PRIMASK), woken by
//!   the UART's receive interrupt pending in the NVIC, so an idle firmware
//!   costs its host nothing.
//! * Timing: SysTick on the processor clock, counting down from `2^24 - 1`;
//!   each command carries the ticks of its control step. Under QEMU with
//!   `-icount shift=0` one instruction is 1 ns of virtual time and the
//!   clock 25 MHz, so a tick is 40 instructions; on a board, a tick is a
//!   core cycle.
//! * Stack: painted at reset; [`stack_probe`] finds the deepest word
//!   written, for the `Stats` answer.
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use core::ptr::{read_volatile, write_volatile};
use cortex_m_rt::entry;
use formctl_wire::frame::{Fed, FrameReader};
use formctl_wire::server::StepTimer;
use formctl_wire::{MAX_FRAME, Server};

/// UART0 of the MPS2 (CMSDK APB UART).
mod uart {
    use super::{read_volatile, write_volatile};
    const BASE: usize = 0x4000_4000;
    const DATA: *mut u32 = BASE as *mut u32;
    const STATE: *mut u32 = (BASE + 0x04) as *mut u32;
    const CTRL: *mut u32 = (BASE + 0x08) as *mut u32;
    const INTCLEAR: *mut u32 = (BASE + 0x0C) as *mut u32;
    const BAUDDIV: *mut u32 = (BASE + 0x10) as *mut u32;
    const TX_FULL: u32 = 1;
    const RX_FULL: u32 = 2;
    /// NVIC set-enable and clear-pending of IRQs 0..31; UART0's receive
    /// interrupt is IRQ 0 on this machine.
    const NVIC_ISER0: *mut u32 = 0xE000_E100 as *mut u32;
    const NVIC_ICPR0: *mut u32 = 0xE000_E280 as *mut u32;
    const RX_IRQ: u32 = 1 << 0;

    pub fn init() {
        // SAFETY: the UART's and the NVIC's registers, written once before
        // use; nothing else touches them.
        unsafe {
            // 25 MHz / 217 = 115200 baud (QEMU ignores the rate, but wants
            // a divider of at least 16).
            write_volatile(BAUDDIV, 217);
            // TX and RX enabled, RX interrupt enabled (it only wakes `wfi`).
            write_volatile(CTRL, 0b1011);
            write_volatile(NVIC_ISER0, RX_IRQ);
        }
    }

    /// The next received byte, sleeping until one comes.
    pub fn read() -> u8 {
        loop {
            // SAFETY: reads and writes of the UART's and NVIC's registers.
            unsafe {
                if read_volatile(STATE) & RX_FULL != 0 {
                    return read_volatile(DATA) as u8;
                }
                // Clear the stale interrupt, look again, then sleep: a byte
                // arriving after the second look leaves the interrupt
                // pending, and `wfi` returns at once.
                write_volatile(INTCLEAR, 2);
                write_volatile(NVIC_ICPR0, RX_IRQ);
                if read_volatile(STATE) & RX_FULL != 0 {
                    continue;
                }
                core::arch::asm!("wfi", options(nomem, nostack));
            }
        }
    }

    pub fn write(bytes: &[u8]) {
        for &b in bytes {
            // SAFETY: reads and writes of the UART's registers.
            unsafe {
                while read_volatile(STATE) & TX_FULL != 0 {}
                write_volatile(DATA, u32::from(b));
            }
        }
    }
}

/// SysTick as a free-running 24-bit down-counter on the processor clock.
struct SysTick {
    start: u32,
}

const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
const SYST_MASK: u32 = 0x00FF_FFFF;

impl SysTick {
    fn init() -> Self {
        // SAFETY: SysTick's registers, set once; no interrupt (TICKINT 0).
        unsafe {
            write_volatile(SYST_RVR, SYST_MASK);
            write_volatile(SYST_CVR, 0);
            // ENABLE | CLKSOURCE = processor clock.
            write_volatile(SYST_CSR, 0b101);
        }
        SysTick { start: 0 }
    }

    fn now() -> u32 {
        // SAFETY: a read of SysTick's current value.
        unsafe { read_volatile(SYST_CVR) & SYST_MASK }
    }
}

impl StepTimer for SysTick {
    fn start(&mut self) {
        self.start = Self::now();
    }

    /// Ticks since `start` (the counter counts down; one wrap at most,
    /// `2^24` ticks, far more than a step takes).
    fn stop(&mut self) -> u32 {
        self.start.wrapping_sub(Self::now()) & SYST_MASK
    }
}

const PAINT: u32 = 0xC0FF_EE11;

unsafe extern "C" {
    /// The top of the stack (cortex-m-rt).
    static _stack_start: u32;
    /// The end of .bss and .uninit (cortex-m-rt): the stack's floor.
    static __sheap: u32;
}

fn stack_bounds() -> (usize, usize) {
    (
        core::ptr::addr_of!(__sheap) as usize,
        core::ptr::addr_of!(_stack_start) as usize,
    )
}

/// Paints the free stack below the current frame.
fn paint_stack() {
    let (floor, _) = stack_bounds();
    let sp: usize;
    // SAFETY: reads the stack pointer.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack)) };
    let mut p = floor.next_multiple_of(4);
    // Below the stack pointer nothing is live (interrupts are masked, no
    // handler runs), so painting it is safe; keep a margin for this call.
    while p + 64 < sp {
        // SAFETY: `p` is in the RAM between .bss and the stack pointer.
        unsafe { write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// `(peak, size)` of the stack in bytes: the deepest word no longer
/// painted.
fn stack_probe() -> (u32, u32) {
    let (floor, top) = stack_bounds();
    let mut p = floor.next_multiple_of(4);
    // SAFETY: reads of the RAM between .bss and the top of the stack.
    while p < top && unsafe { read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    ((top - p) as u32, (top - floor) as u32)
}

#[entry]
fn main() -> ! {
    // SAFETY: masks interrupts: the receive interrupt only wakes `wfi`.
    unsafe { core::arch::asm!("cpsid i", options(nomem, nostack)) };
    paint_stack();
    uart::init();
    let mut timer = SysTick::init();
    let mut server = Server::new().with_stack_probe(stack_probe);
    let mut reader = FrameReader::<MAX_FRAME>::new();
    let mut out = [0u8; MAX_FRAME];
    loop {
        let n = match reader.feed(uart::read()) {
            Fed::Pending => 0,
            Fed::Overflow(len) => server.refuse_overlong(len, &mut out),
            Fed::Frame(frame) => server.handle(frame, &mut out, &mut timer),
        };
        uart::write(&out[..n]);
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // Not reached: the server answers every input without panicking. A
    // firmware that stops answering is reported by the host's timeout.
    loop {
        // SAFETY: sleeps forever.
        unsafe { core::arch::asm!("wfi", options(nomem, nostack)) };
    }
}
