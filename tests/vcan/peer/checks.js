'use strict';
// Named checks and the facts they compare against, written out by hand from the CiA texts (not
// taken from node-canopen or from this repository's code).

const hex = (v, digits = 8) => '0x' + (v >>> 0).toString(16).toUpperCase().padStart(digits, '0');

// CiA 301 v4.2.0 table 22, the SDO abort codes the checks meet.
const ABORT = {
    TOGGLE_BIT: 0x05030000,
    TIMEOUT: 0x05040000,
    COMMAND_SPECIFIER: 0x05040001, // client/server command specifier not valid or unknown
    UNSUPPORTED_ACCESS: 0x06010000,
    WRITE_READ_ONLY: 0x06010002, // attempt to write a read only object
    NO_OBJECT: 0x06020000, // object does not exist in the object dictionary
    NOT_MAPPABLE: 0x06040041, // object cannot be mapped to the PDO
    PDO_LENGTH: 0x06040042, // number and length of the objects would exceed PDO length
    LENGTH_MISMATCH: 0x06070010, // data type does not match, length does not match
    LENGTH_TOO_HIGH: 0x06070012, // data type does not match, length too high
    NO_SUBINDEX: 0x06090011, // sub-index does not exist
    INVALID_VALUE: 0x06090030, // invalid value for parameter (download only)
    DEVICE_STATE: 0x08000022, // not stored because of the present device state
};

// CiA 402 (IEC 61800-7-201) statusword: the state is bits 0-3, 5 and 6 ("x" bits masked out).
const STATE = {
    'not ready to switch on': { mask: 0x4F, value: 0x00 }, // xxxx xxxx x0xx 0000
    'switch on disabled': { mask: 0x4F, value: 0x40 }, //     xxxx xxxx x1xx 0000
    'ready to switch on': { mask: 0x6F, value: 0x21 }, //     xxxx xxxx x01x 0001
    'switched on': { mask: 0x6F, value: 0x23 }, //            xxxx xxxx x01x 0011
    'operation enabled': { mask: 0x6F, value: 0x27 }, //      xxxx xxxx x01x 0111
    'quick stop active': { mask: 0x6F, value: 0x07 }, //      xxxx xxxx x00x 0111
    'fault reaction active': { mask: 0x4F, value: 0x0F }, //  xxxx xxxx x0xx 1111
    'fault': { mask: 0x4F, value: 0x08 }, //                  xxxx xxxx x0xx 1000
};

function stateOf(statusword) {
    for (const [name, p] of Object.entries(STATE)) {
        if ((statusword & p.mask) === p.value)
            return name;
    }
    return 'no CiA 402 state';
}

// CiA 402 controlword commands (bits 0-3 and 7).
const CONTROLWORD = {
    SHUTDOWN: 0x0006,
    SWITCH_ON: 0x0007,
    ENABLE_OPERATION: 0x000F,
    QUICK_STOP: 0x0002,
    DISABLE_VOLTAGE: 0x0000,
    FAULT_RESET: 0x0080,
};

class Checks {
    constructor(title) {
        this.title = title;
        this.failed = [];
        this.passed = 0;
        this.notes = [];
        this.started = Date.now();
    }

    // Seconds since the start, in front of each line: where a slow VM spends its time.
    stamp() {
        return `[${((Date.now() - this.started) / 1000).toFixed(1).padStart(5)} s]`;
    }

    check(name, ok, detail = '') {
        if (ok)
            this.passed += 1;
        else
            this.failed.push(name);
        console.log(`${this.stamp()} ${ok ? 'PASS' : 'FAIL'} ${name}${detail ? ': ' + detail : ''}`);
        return ok;
    }

    equal(name, actual, expected, fmt = (v) => String(v)) {
        return this.check(name, actual === expected,
            actual === expected ? fmt(actual) : `got ${fmt(actual)}, expected ${fmt(expected)}`);
    }

    // A target the code does not meet yet: reported, and a failure only when `enforced`.
    target(name, ok, detail, enforced) {
        if (enforced)
            return this.check(name, ok, detail);
        console.log(`${this.stamp()} ${ok ? 'PASS' : 'TODO'} ${name} (target, not enforced yet)${detail ? ': ' + detail : ''}`);
        if (!ok)
            this.notes.push(name);
        return ok;
    }

    note(text) {
        console.log(`${this.stamp()} NOTE ${text}`);
    }

    finish() {
        const todo = this.notes.length ? `, targets not met yet: ${this.notes.join(', ')}` : '';
        if (this.failed.length) {
            console.log(`${this.title}: ${this.failed.length} FAILED (${this.failed.join(', ')}), `
                + `${this.passed} passed${todo}`);
            return 1;
        }
        console.log(`${this.title}: all ${this.passed} checks passed${todo}`);
        return 0;
    }
}

// An SDO transfer by node-canopen's client, as {data} or {abort} (the abort code, 0x05040000
// also for the client's own timeout).
async function sdoUpload(device, node, index, subIndex, options = {}) {
    try {
        const data = await device.sdo.upload({
            serverId: node, index, subIndex, timeout: options.timeoutMs || 2000,
            blockTransfer: !!options.block,
        });
        return { data };
    }
    catch (e) {
        if (e.code === undefined)
            throw e;
        return { abort: e.code >>> 0 };
    }
}

async function sdoDownload(device, node, index, subIndex, data, options = {}) {
    try {
        await device.sdo.download({
            serverId: node, index, subIndex, data: Buffer.from(data),
            timeout: options.timeoutMs || 2000, blockTransfer: !!options.block,
        });
        return {};
    }
    catch (e) {
        if (e.code === undefined)
            throw e;
        return { abort: e.code >>> 0 };
    }
}

const u8 = (v) => Buffer.from([v & 0xFF]);
const u16 = (v) => { const b = Buffer.alloc(2); b.writeUInt16LE(v & 0xFFFF); return b; };
const u32 = (v) => { const b = Buffer.alloc(4); b.writeUInt32LE(v >>> 0); return b; };

module.exports = {
    hex, ABORT, STATE, stateOf, CONTROLWORD, Checks, sdoUpload, sdoDownload, u8, u16, u32,
};
