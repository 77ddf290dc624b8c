'use strict';
// The peer's side of vcan0: one raw SocketCAN socket (the `socketcan` addon) shared by a
// node-canopen Device and the checks, which watch the frames themselves. A raw socket does not
// receive its own frames (CAN_RAW_RECV_OWN_MSGS is off), so a Device never hears itself.

const path = require('path');
// The socketcan package's native addon itself: its JavaScript wrapper (createRawChannel is
// `new RawChannel(name, timestamps, protocol, false)`) also loads a KCD/XML parser, which under
// the VM's emulation costs tens of seconds of start-up for nothing used here.
const can = require(path.join(path.dirname(require.resolve('socketcan/package.json')),
    'build', 'Release', 'can.node'));

class Bus {
    constructor(iface) {
        this.iface = iface;
        this.channel = new can.RawChannel(iface, true, 1, false); // CAN_RAW, blocking send
        this.listeners = new Set();
        this.channel.addListener('onMessage', (m) => this._receive(m));
        this.channel.start();
    }

    _receive(m) {
        if (m.ext || m.rtr || m.err)
            return; // this system uses 11-bit data frames only
        const frame = { id: m.id, data: Buffer.from(m.data) };
        for (const listener of [...this.listeners])
            listener(frame);
    }

    send(id, data = Buffer.alloc(0)) {
        this.channel.send({ id, ext: false, rtr: false, data: Buffer.from(data) });
    }

    // Connects a node-canopen Device: its frames go out here, every frame heard goes to it.
    attach(device) {
        device.addListener('message', (m) => this.send(m.id, m.data));
        return this.listen((f) => device.receive({ id: f.id, data: f.data, len: f.data.length }));
    }

    listen(listener) {
        this.listeners.add(listener);
        return () => this.listeners.delete(listener);
    }

    // Frames matching `pred` from now on, until the returned stop() is called.
    collect(pred = () => true) {
        const frames = [];
        const stop = this.listen((f) => {
            if (pred(f))
                frames.push(f);
        });
        return { frames, stop };
    }

    // The first frame matching `pred` within timeoutMs, else null.
    waitFor(pred, timeoutMs) {
        return new Promise((resolve) => {
            const stop = this.listen((f) => {
                if (pred(f)) {
                    clearTimeout(timer);
                    stop();
                    resolve(f);
                }
            });
            const timer = setTimeout(() => {
                stop();
                resolve(null);
            }, timeoutMs);
        });
    }

    close() {
        this.channel.stop();
    }
}

// "ID#HEX" as candump -L and cansend write it.
function frameText(f) {
    return f.id.toString(16).toUpperCase().padStart(3, '0') + '#'
        + f.data.toString('hex').toUpperCase();
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

module.exports = { Bus, frameText, sleep };
