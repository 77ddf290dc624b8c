'use strict';
// node-canopen as the master against crane-sim on vcan0: an implementation of CiA 301/402 that
// shares no code with this repository reads and writes the simulated drive's objects by SDO
// (expedited, segmented, the aborts), maps a PDO and watches it on SYNC, and walks the drive
// through the CiA 402 states. Every expected value is written here by hand from CiA 301 / 402
// (checks.js) or from crane-sim's documented dictionary (tools/crane_sim/drive_402.hpp,
// README "CANopen on the bus").
//
//   node master.js --interface vcan0 --crane-sim PATH --scenario FILE --log FILE
//
// It starts crane-sim itself (after its own socket is open, so it sees the boot-up messages) and
// stops it at the end. Exit status 0 when every check passed, 1 otherwise.

const { spawn } = require('child_process');
const fs = require('fs');
const { Device } = require('canopen');
const { Bus, frameText, sleep } = require('./bus');
const {
    hex, ABORT, STATE, stateOf, CONTROLWORD: CW, Checks, sdoUpload, sdoDownload, u8, u16, u32,
} = require('./checks');

const DRIVE = 1;
const MASTER = 0x7F;
const SYNC = 0x080;
// Each frame may wait for a process that the loaded VM does not schedule for a while.
const FRAME_TIMEOUT_MS = 5000;

function args() {
    const a = {};
    const argv = process.argv.slice(2);
    for (let i = 0; i < argv.length; i += 2)
        a[argv[i].replace(/^--/, '')] = argv[i + 1];
    for (const k of ['interface', 'crane-sim', 'scenario', 'log']) {
        if (!a[k])
            throw new Error(`missing --${k}`);
    }
    return a;
}

class Master {
    constructor(bus, checks) {
        this.bus = bus;
        this.c = checks;
        this.device = new Device({ id: MASTER });
        for (const node of [1, 2, 3])
            this.device.eds.addSdoClientParameter(node, 0x600 + node, 0x580 + node);
        bus.attach(this.device);
        this.device.start(); // NMT pre-operational: the SDO client runs; no heartbeat (0x1017 absent)
    }

    async up(index, sub, options) {
        return sdoUpload(this.device, DRIVE, index, sub, options);
    }

    async down(index, sub, data) {
        return sdoDownload(this.device, DRIVE, index, sub, data);
    }

    async upU(name, index, sub, bytes) {
        const r = await this.up(index, sub);
        if (r.abort !== undefined) {
            this.c.check(name, false, `upload of ${hex(index, 4)}:${sub} aborted ${hex(r.abort)}`);
            return null;
        }
        if (!this.c.equal(`${name} (expedited, ${bytes} bytes)`, r.data.length, bytes))
            return null;
        return r.data.readUIntLE(0, bytes);
    }

    async expectAbort(name, promise, expected) {
        const r = await promise;
        const want = Array.isArray(expected) ? expected : [expected];
        const ok = r.abort !== undefined && want.includes(r.abort);
        return this.c.check(name, ok, r.abort === undefined
            ? `no abort, expected ${want.map((v) => hex(v)).join(' or ')}`
            : `abort ${hex(r.abort)}${ok ? '' : ', expected ' + want.map((v) => hex(v)).join(' or ')}`);
    }

    async statusword() {
        const r = await this.up(0x6041, 0);
        return r.data && r.data.length === 2 ? r.data.readUInt16LE(0) : null;
    }

    async expectState(name, state) {
        const sw = await this.statusword();
        const p = STATE[state];
        return this.c.check(name, sw !== null && (sw & p.mask) === p.value,
            sw === null ? 'statusword not read'
                : `statusword ${hex(sw, 4)} = ${stateOf(sw)} (want ${state}: & ${hex(p.mask, 2)} == ${hex(p.value, 2)})`);
    }

    async controlword(name, cw) {
        const r = await this.down(0x6040, 0, u16(cw));
        return this.c.check(name, r.abort === undefined,
            r.abort === undefined ? `0x6040 = ${hex(cw, 4)}` : `aborted ${hex(r.abort)}`);
    }

    // n SYNCs, a little apart so that crane-sim (lockstep) answers each before the next.
    async syncs(n, gapMs = 10) {
        for (let i = 0; i < n; ++i) {
            this.bus.send(SYNC);
            await sleep(gapMs);
        }
        await sleep(200);
    }
}

async function bootUp(bus, c, a) {
    const seen = bus.collect((f) => f.id >= 0x701 && f.id <= 0x703 && f.data.length === 1
        && f.data[0] === 0x00);
    const log = fs.openSync(a.log, 'w');
    const sim = spawn(a['crane-sim'],
        ['--interface', a.interface, '--scenario', a.scenario, '--lockstep'],
        { stdio: ['ignore', log, log] });
    const exited = new Promise((resolve) => sim.on('exit', (code, signal) => resolve({ code, signal })));
    const deadline = Date.now() + 60000;
    while (seen.frames.length < 3 && Date.now() < deadline)
        await sleep(20);
    seen.stop();
    // CiA 301 7.2.8.3.2.2: boot-up is the heartbeat COB-ID 0x700 + node with one byte 0x00.
    c.check('boot-up of nodes 1, 2, 3 (0x701#00, 0x702#00, 0x703#00)',
        [0x701, 0x702, 0x703].every((id) => seen.frames.some((f) => f.id === id)),
        seen.frames.map(frameText).join(' '));
    return { sim, exited };
}

async function identity(m, c) {
    c.equal('0x1000 device type (CiA 402 drive, servo: 0x00020192)',
        await m.upU('0x1000', 0x1000, 0, 4), 0x00020192, hex);
    c.equal('0x1018:00 identity entries', await m.upU('0x1018:00', 0x1018, 0, 1), 4);
    c.equal('0x1018:01 vendor-ID', await m.upU('0x1018:01', 0x1018, 1, 4), 0x00000A5A, hex);
    c.equal('0x1018:02 product code', await m.upU('0x1018:02', 0x1018, 2, 4), 0x00000402, hex);
    c.equal('0x1018:03 revision', await m.upU('0x1018:03', 0x1018, 3, 4), 0x00010000, hex);
    c.equal('0x1018:04 serial', await m.upU('0x1018:04', 0x1018, 4, 4), 0x51000001, hex);
    // Segmented upload (CiA 301 7.2.4.3.5-7): the name is longer than the 4 expedited bytes.
    const name = await m.up(0x1008, 0);
    c.equal('0x1008 device name (segmented upload)',
        name.data ? name.data.toString('latin1') : `abort ${hex(name.abort)}`,
        'crane-sim CiA 402 drive');
    const sw = await m.statusword();
    c.check('0x6041 statusword after power-on: switch on disabled',
        sw !== null && (sw & 0x4F) === 0x40, sw === null ? 'not read' : hex(sw, 4));
    c.equal('0x6061 modes of operation display (10 = CST)', await m.upU('0x6061', 0x6061, 0, 1), 10);
}

async function downloads(m, c) {
    // Expedited downloads of 1, 2 and 4 bytes, each read back.
    let r = await m.down(0x6060, 0, u8(9));
    c.check('download 0x6060 = 9 (1 byte)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    c.equal('0x6061 follows 0x6060 (9 = CSV)', await m.upU('0x6061', 0x6061, 0, 1), 9);
    await m.down(0x6060, 0, u8(10));
    r = await m.down(0x6040, 0, u16(0x0100));
    c.check('download 0x6040 = 0x0100 (2 bytes)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    c.equal('0x6040 reads back', await m.upU('0x6040', 0x6040, 0, 2), 0x0100, (v) => hex(v, 4));
    await m.down(0x6040, 0, u16(0));
    r = await m.down(0x1006, 0, u32(1000));
    c.check('download 0x1006 = 1000 us (4 bytes)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    c.equal('0x1006 reads back', await m.upU('0x1006', 0x1006, 0, 4), 1000);
    // A segmented download (more than 4 bytes): crane-sim has no writable object longer than 4
    // bytes, so the server must refuse it at the initiate: to a 4-byte object as a length
    // mismatch, to the constant device name as a read-only object.
    await m.expectAbort('segmented download of 5 bytes to u32 0x1006: length does not match',
        m.down(0x1006, 0, Buffer.from([1, 2, 3, 4, 5])), [ABORT.LENGTH_MISMATCH, ABORT.LENGTH_TOO_HIGH]);
    await m.expectAbort('segmented download to the constant 0x1008: read only',
        m.down(0x1008, 0, Buffer.from('renamed drive')), ABORT.WRITE_READ_ONLY);
    c.equal('0x1006 unchanged after the refused download', await m.upU('0x1006', 0x1006, 0, 4), 1000);
}

async function aborts(m, c) {
    await m.expectAbort('upload 0x2FFF:00 (no such object)', m.up(0x2FFF, 0), ABORT.NO_OBJECT);
    await m.expectAbort('download 0x5FFF:00 (no such object)', m.down(0x5FFF, 0, u8(1)), ABORT.NO_OBJECT);
    await m.expectAbort('upload 0x1018:07 (no such sub-index)', m.up(0x1018, 7), ABORT.NO_SUBINDEX);
    await m.expectAbort('download 0x1018:01 (read only)', m.down(0x1018, 1, u32(1)), ABORT.WRITE_READ_ONLY);
    await m.expectAbort('download 0x6041 (read only)', m.down(0x6041, 0, u16(0)), ABORT.WRITE_READ_ONLY);
    await m.expectAbort('download 0x6060 = 5 (mode not supported)', m.down(0x6060, 0, u8(5)), ABORT.INVALID_VALUE);
    await m.expectAbort('download 2 bytes to the 1-byte 0x6060', m.down(0x6060, 0, u16(10)),
        [ABORT.LENGTH_MISMATCH, ABORT.LENGTH_TOO_HIGH]);
    // Block transfer (CiA 301 7.2.4.3.9): crane-sim's server has none, and says so.
    await m.expectAbort('block upload of 0x1008 (block transfer not supported)',
        m.up(0x1008, 0, { block: true }), ABORT.COMMAND_SPECIFIER);
    c.equal('0x6060 unchanged after the refused writes', await m.upU('0x6060', 0x6060, 0, 1), 10);
}

// TPDO3 (0x1802 / 0x1A02) remapped as CiA 301 7.5.2.35/36 describe: COB-ID invalid, mapping
// count 0, entries, count, COB-ID valid; then seen on SYNC.
async function pdoMapping(m, c) {
    const cob = await m.upU('0x1802:01', 0x1802, 1, 4);
    c.check('TPDO3 not valid by default (0x1802:01 bit 31)', cob !== null && (cob & 0x80000000) !== 0,
        cob === null ? '' : hex(cob));
    c.equal('TPDO1 0x1800:01 = 0x181 valid', await m.upU('0x1800:01', 0x1800, 1, 4), 0x181, hex);
    c.equal('TPDO1 mapping 0x1A00:01 = statusword 0x60410010', await m.upU('0x1A00:01', 0x1A00, 1, 4),
        0x60410010, hex);
    const steps = [
        ['0x1802:01 = 0x80000381 (invalid)', 0x1802, 1, u32(0x80000381)],
        ['0x1802:02 = 1 (synchronous, every SYNC)', 0x1802, 2, u8(1)],
        ['0x1A02:00 = 0', 0x1A02, 0, u8(0)],
        ['0x1A02:01 = 0x60640020 (position actual)', 0x1A02, 1, u32(0x60640020)],
        ['0x1A02:02 = 0x60410010 (statusword)', 0x1A02, 2, u32(0x60410010)],
    ];
    for (const [what, index, sub, data] of steps) {
        const r = await m.down(index, sub, data);
        c.check(`map TPDO3: ${what}`, r.abort === undefined, r.abort ? `aborted ${hex(r.abort)}` : '');
    }
    // Mapping errors while the count is 0 (CiA 301: 0x06020000 / 0x06040041 at the entry,
    // 0x06040042 at the count).
    await m.expectAbort('map a non-existent object 0x2FFF:00', m.down(0x1A02, 3, u32(0x2FFF0010)),
        [ABORT.NO_OBJECT, ABORT.NOT_MAPPABLE]);
    await m.expectAbort('map the non-mappable 0x1018:01', m.down(0x1A02, 3, u32(0x10180120)), ABORT.NOT_MAPPABLE);
    await m.down(0x1A02, 3, u32(0x60640020));
    await m.down(0x1A02, 4, u32(0x606C0020));
    await m.expectAbort('mapping count 4 = 112 bits (over 64)', m.down(0x1A02, 0, u8(4)),
        [ABORT.PDO_LENGTH, ABORT.LENGTH_TOO_HIGH]);
    let r = await m.down(0x1A02, 0, u8(2));
    c.check('map TPDO3: 0x1A02:00 = 2', r.abort === undefined, r.abort ? hex(r.abort) : '');
    // CiA 301: the mapping may change only while the PDO is not valid; our stack's answer for a
    // write then is reported (not pinned: CiA 301 gives no one code for it).
    r = await m.down(0x1802, 1, u32(0x381));
    c.check('map TPDO3: 0x1802:01 = 0x381 (valid)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    const busy = await m.down(0x1A02, 0, u8(0));
    c.check('mapping write refused while TPDO3 is valid', busy.abort !== undefined,
        busy.abort !== undefined ? `abort ${hex(busy.abort)}` : 'accepted');
    c.equal('0x1A02:00 still 2', await m.upU('0x1A02:00', 0x1A02, 0, 1), 2);

    const sw = await m.statusword();
    const pos = await m.upU('0x6064', 0x6064, 0, 4);
    // NMT start (CiA 301 7.2.8.3.1: 0x000 [01, node]); PDOs flow only in operational.
    m.device.nmt.startNode(DRIVE);
    const hb = await m.bus.waitFor((f) => f.id === 0x701 && f.data[0] === 0x05, FRAME_TIMEOUT_MS);
    c.check('heartbeat 0x701#05 after NMT start (operational)', hb !== null, hb ? frameText(hb) : 'none');
    const tpdo = m.bus.collect((f) => f.id === 0x381 || f.id === 0x181 || f.id === 0x281);
    const n = 20;
    await m.syncs(n);
    tpdo.stop();
    const t3 = tpdo.frames.filter((f) => f.id === 0x381);
    c.equal(`TPDO3 0x381 once per SYNC (${n} SYNCs)`, t3.length, n);
    c.equal(`TPDO1 0x181 once per SYNC (${n} SYNCs)`, tpdo.frames.filter((f) => f.id === 0x181).length, n);
    c.check('TPDO3 frames: 6 bytes, position 0x6064 i32 then statusword 0x6041 u16',
        t3.length > 0 && t3.every((f) => f.data.length === 6 && f.data.readInt32LE(0) === (pos | 0)
            && f.data.readUInt16LE(4) === sw),
        t3.length ? `${frameText(t3[0])} (SDO: position ${pos}, statusword ${hex(sw, 4)})` : 'none');
    // Transmission type 2: every second SYNC.
    await m.down(0x1802, 1, u32(0x80000381));
    r = await m.down(0x1802, 2, u8(2));
    await m.down(0x1802, 1, u32(0x381));
    c.check('TPDO3 transmission type 2 (every 2nd SYNC)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    const t3b = m.bus.collect((f) => f.id === 0x381);
    await m.syncs(n);
    t3b.stop();
    c.equal(`TPDO3 with type 2: ${n / 2} frames for ${n} SYNCs`, t3b.frames.length, n / 2);
    // Invalid again: it stops.
    await m.down(0x1802, 1, u32(0x80000381));
    const t3c = m.bus.collect((f) => f.id === 0x381);
    await m.syncs(5);
    t3c.stop();
    c.equal('TPDO3 invalid (bit 31): no 0x381 on SYNC', t3c.frames.length, 0);
}

async function walk402(m, c) {
    await m.expectState('402: start in switch on disabled', 'switch on disabled');
    await m.controlword('402: shutdown', CW.SHUTDOWN);
    await m.expectState('402: shutdown -> ready to switch on', 'ready to switch on');
    await m.controlword('402: switch on', CW.SWITCH_ON);
    await m.expectState('402: switch on -> switched on', 'switched on');
    await m.controlword('402: enable operation', CW.ENABLE_OPERATION);
    await m.expectState('402: enable operation -> operation enabled', 'operation enabled');
    // The statusword of operation enabled also by TPDO1 at the next SYNC.
    const t1 = m.bus.waitFor((f) => f.id === 0x181, FRAME_TIMEOUT_MS);
    m.bus.send(SYNC);
    const f = await t1;
    const sw = f && f.data.length >= 2 ? f.data.readUInt16LE(0) : null;
    c.check('402: TPDO1 statusword shows operation enabled, voltage enabled (bit 4)',
        sw !== null && (sw & 0x6F) === 0x27 && (sw & 0x10) !== 0, sw === null ? 'no TPDO1' : hex(sw, 4));
    // Quick stop with the default option 2 (CiA 402: ramp, then switch on disabled).
    c.equal('402: 0x605A quick stop option code default 2', await m.upU('0x605A', 0x605A, 0, 2), 2);
    await m.controlword('402: quick stop', CW.QUICK_STOP);
    await m.expectState('402: quick stop -> quick stop active', 'quick stop active');
    await m.syncs(20);
    await m.expectState('402: quick stop (option 2) completed at rest -> switch on disabled',
        'switch on disabled');
    // Option 6 (stay in quick stop active), then disable voltage (transition 12).
    let r = await m.down(0x605A, 0, u16(6));
    c.check('402: 0x605A = 6', r.abort === undefined, r.abort ? hex(r.abort) : '');
    for (const cw of [CW.SHUTDOWN, CW.SWITCH_ON, CW.ENABLE_OPERATION])
        await m.down(0x6040, 0, u16(cw));
    await m.expectState('402: enabled again', 'operation enabled');
    await m.controlword('402: quick stop (option 6)', CW.QUICK_STOP);
    await m.syncs(20);
    await m.expectState('402: option 6 stays in quick stop active at rest', 'quick stop active');
    await m.controlword('402: disable voltage', CW.DISABLE_VOLTAGE);
    await m.expectState('402: disable voltage -> switch on disabled', 'switch on disabled');
    r = await m.down(0x605A, 0, u16(2));
    // Enable operation straight from switch on disabled is no transition: the state stays.
    await m.controlword('402: enable operation from switch on disabled', CW.ENABLE_OPERATION);
    await m.expectState('402: no transition from switch on disabled on enable operation',
        'switch on disabled');
    await m.down(0x6040, 0, u16(CW.DISABLE_VOLTAGE));
}

// The drive watches the master's heartbeat (0x1016:01 = node << 16 | ms): one heartbeat, then
// silence -> EMCY 0x8130 (CiA 301 heartbeat error) and Fault; fault reset on bit 7's rising edge.
async function heartbeatFault(m, c) {
    for (const cw of [CW.SHUTDOWN, CW.SWITCH_ON, CW.ENABLE_OPERATION])
        await m.down(0x6040, 0, u16(cw));
    let r = await m.down(0x1016, 1, u32((MASTER << 16) | 200));
    c.check('0x1016:01 = 0x007F00C8 (watch node 127, 200 ms)', r.abort === undefined, r.abort ? hex(r.abort) : '');
    const emcy = m.bus.waitFor((f) => f.id === 0x081, 10000);
    m.bus.send(0x700 + MASTER, Buffer.from([0x05]));
    const e = await emcy;
    c.check('EMCY 0x081: error code 0x8130 (heartbeat), error register bits 0 and 4',
        e !== null && e.data.length === 8 && e.data.readUInt16LE(0) === 0x8130 && (e.data[2] & 0x11) === 0x11,
        e ? frameText(e) : 'no EMCY within 10 s');
    await m.expectState('402: master heartbeat lost -> fault', 'fault');
    await m.down(0x1016, 1, u32(0));
    await m.controlword('402: fault reset, bit 7 low', CW.DISABLE_VOLTAGE);
    await m.controlword('402: fault reset, bit 7 rising', CW.FAULT_RESET);
    await m.expectState('402: fault reset -> switch on disabled', 'switch on disabled');
}

async function main() {
    const a = args();
    const c = new Checks('node-canopen master against crane-sim');
    const bus = new Bus(a.interface);
    const m = new Master(bus, c);
    let sim = null;
    try {
        sim = await bootUp(bus, c, a);
        await identity(m, c);
        await downloads(m, c);
        await aborts(m, c);
        await pdoMapping(m, c);
        await walk402(m, c);
        await heartbeatFault(m, c);
    }
    catch (e) {
        c.check('master ran to the end', false, e.stack || String(e));
    }
    finally {
        if (sim) {
            sim.sim.kill('SIGTERM');
            const end = await Promise.race([sim.exited, sleep(10000).then(() => null)]);
            c.check('crane-sim ended on SIGTERM with status 0', end !== null && end.code === 0,
                end ? `code ${end.code} signal ${end.signal}` : 'still running after 10 s');
            if (!end)
                sim.sim.kill('SIGKILL');
        }
        m.device.stop();
        bus.close();
    }
    return c.finish();
}

main().then((status) => process.exit(status), (e) => {
    console.error(e);
    process.exit(1);
});
