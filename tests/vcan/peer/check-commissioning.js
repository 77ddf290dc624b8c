'use strict';
// What antiswayd did to the node-canopen drive (device.js), from the drive's own snapshot: its
// object dictionary afterwards, the SDO requests it received in order, its NMT and CiA 402 states.
// The expected values are written out by hand from config/sim/daemon-sim.yaml and README
// "CANopen on the bus" (drive node 1, TPDO1 0x181 statusword + velocity, TPDO2 0x281 position +
// torque, RPDO1 0x201 controlword + target torque, all synchronous; heartbeat 100 ms; the
// daemon's heartbeat watched (0x1016:01); CST) and CiA 301's PDO procedure (7.5.2.35/36).
//
//   node check-commissioning.js --snapshot FILE --phase commission-only|run
//                               [--cycle-us N] [--master-heartbeat-ms N] [--enforce-extra-pdos-invalid 0|1]
//
// Exit status 0 when every enforced check passed.

const fs = require('fs');
const { hex, Checks, stateOf } = require('./checks');

function args() {
    const a = { 'enforce-extra-pdos-invalid': '0' };
    const argv = process.argv.slice(2);
    for (let i = 0; i < argv.length; i += 2)
        a[argv[i].replace(/^--/, '')] = argv[i + 1];
    return a;
}

// NmtState of node-canopen (its values are CiA 301's heartbeat states).
const NMT = { 0: 'initialising', 4: 'stopped', 5: 'operational', 127: 'pre-operational' };

const CONFIGURED = [
    { name: 'TPDO1', comm: 0x1800, cob: 0x181, map: [0x60410010, 0x606C0020] },
    { name: 'TPDO2', comm: 0x1801, cob: 0x281, map: [0x60640020, 0x60770010] },
    { name: 'RPDO1', comm: 0x1400, cob: 0x201, map: [0x60400010, 0x60710010] },
];
// The drive's other default PDOs, valid when the drive boots (device.js): commissioning leaves
// them as they are today.
const EXTRA = [
    { name: 'RPDO2', comm: 0x1401, cob: 0x301 },
    { name: 'RPDO3', comm: 0x1402, cob: 0x401 },
    { name: 'RPDO4', comm: 0x1403, cob: 0x501 },
    { name: 'TPDO3', comm: 0x1802, cob: 0x381 },
    { name: 'TPDO4', comm: 0x1803, cob: 0x481 },
];

const key = (index) => '0x' + index.toString(16).toUpperCase().padStart(4, '0');
const obj = (index, sub) => `${key(index)}:${sub.toString(16).toUpperCase().padStart(2, '0')}`;

// `a`: phase, cycle-us, master-heartbeat-ms, enforce-extra-pdos-invalid (strings, as on the
// command line). Returns the exit status.
function checkSnapshot(snap, a) {
    const od = snap.od;
    const c = new Checks(`antiswayd ${a.phase} against the node-canopen drive`);
    const value = (index, sub) => (sub === undefined ? od[key(index)] : (od[key(index)] || {})[sub]);

    for (const p of CONFIGURED) {
        c.equal(`${p.name} ${obj(p.comm, 1)} COB-ID, valid`, value(p.comm, 1), p.cob, hex);
        c.equal(`${p.name} ${obj(p.comm, 2)} transmission type 1 (every SYNC)`, value(p.comm, 2), 1);
        const map = p.comm + 0x200;
        c.equal(`${p.name} ${obj(map, 0)} number of mapped objects`, value(map, 0), p.map.length);
        p.map.forEach((m, i) => c.equal(`${p.name} ${obj(map, i + 1)}`, value(map, i + 1), m, hex));
        // CiA 301's order: COB-ID invalid, (type), count 0, entries, count, COB-ID valid.
        const writes = snap.sdo.filter((s) => s.op === 'write'
            && (s.object.startsWith(key(p.comm)) || s.object.startsWith(key(map))));
        const seq = writes.map((s) => `${s.object}=${hex(s.value)}`);
        const want = [`${obj(p.comm, 1)}=${hex(p.cob | 0x80000000)}`, `${obj(p.comm, 2)}=${hex(1)}`,
            `${obj(map, 0)}=${hex(0)}`, ...p.map.map((m, i) => `${obj(map, i + 1)}=${hex(m)}`),
            `${obj(map, 0)}=${hex(p.map.length)}`, `${obj(p.comm, 1)}=${hex(p.cob)}`];
        c.check(`${p.name} written in CiA 301's order (invalid, type, count 0, entries, count, valid)`,
            seq.join(' ') === want.join(' '), seq.join(' '));
    }
    c.equal('0x1006 communication cycle period (can.sync_period_s in us)', value(0x1006),
        Number(a['cycle-us'] || 1000));
    c.equal('0x1017 producer heartbeat time 100 ms', value(0x1017), 100);
    const hbMs = Number(a['master-heartbeat-ms'] || 250);
    c.equal(`0x1016:01 consumer heartbeat: node 127, ${hbMs} ms`, value(0x1016, 1), (127 << 16) | hbMs, hex);
    c.equal('0x6060 modes of operation = 10 (CST), written by commissioning', value(0x6060), 10);
    c.equal('0x6061 modes of operation display = 10', value(0x6061), 10);
    const identityReads = snap.sdo.filter((s) => s.op === 'read' && s.object.startsWith('0x1018'));
    c.check('identity 0x1018:01..03 read', ['0x1018:01', '0x1018:02', '0x1018:03'].every(
        (o) => identityReads.some((s) => s.object === o)), identityReads.map((s) => s.object).join(' '));
    c.check('rated torque 0x6076 read', snap.sdo.some((s) => s.op === 'read' && s.object === '0x6076:00'));
    const nmt = snap.nmt.map((s) => NMT[s] || String(s));
    c.check('NMT: started (operational) after commissioning', nmt.includes('operational'), nmt.join(' -> '));
    c.check('TPDO1 0x181 and TPDO2 0x281 sent on SYNC while operational',
        (snap.transmitted['0x181'] || 0) > 0 && (snap.transmitted['0x281'] || 0) > 0,
        `0x181 x${snap.transmitted['0x181'] || 0}, 0x281 x${snap.transmitted['0x281'] || 0}`);

    const reached = snap.states.filter((s) => s.endsWith('-> operation enabled')).length;
    if (a.phase === 'commission-only') {
        c.check('--commission-only never enabled the drive', reached === 0 && snap.controlwords.every(
            (cw) => (cw & 0x8F) !== 0x0F), `states: ${snap.states.join(', ') || 'none'}`);
        c.equal('--commission-only leaves the drive in NMT pre-operational', nmt[nmt.length - 1],
            'pre-operational');
    }
    else {
        c.check('antiswayd enabled the drive by RPDO1 (0x201): operation enabled reached',
            reached > 0 && snap.rpdo1Controlwords.some((cw) => (cw & 0x8F) === 0x0F),
            `states: ${snap.states.join(', ')}; RPDO1 frames ${snap.rpdo1Controlwords.length}`);
        c.check('antiswayd disabled the drive at its exit', snap.state402 !== 'operation enabled',
            `last state ${snap.state402}, last controlword ${hex(snap.controlwords[snap.controlwords.length - 1] || 0, 4)}`);
    }

    // The target of the commissioning change under way: every PDO commissioning does not
    // configure is left invalid (bit 31), so no stray frame on its COB-ID reaches the controlword
    // and no TPDO the daemon does not read loads the bus.
    const enforced = a['enforce-extra-pdos-invalid'] === '1';
    const seen = EXTRA.map((p) => {
        const v = value(p.comm, 1);
        const id = '0x' + p.cob.toString(16).toUpperCase();
        const tx = p.name.startsWith('TPDO') ? `, sent x${snap.transmitted[id] || 0}` : '';
        return { p, v, ok: v !== undefined && (v & 0x80000000) !== 0, text: `${p.name} ${obj(p.comm, 1)} = ${v === undefined ? 'missing' : hex(v)}${tx}` };
    });
    for (const s of seen)
        c.note(`extra PDO after ${a.phase}: ${s.text}${s.ok ? ' (invalid)' : ' (VALID)'}`);
    c.target('extra PDOs invalid after commissioning', seen.every((s) => s.ok),
        seen.filter((s) => !s.ok).map((s) => s.p.name).join(', ') + (seen.every((s) => s.ok) ? 'all invalid' : ' still valid'),
        enforced);
    c.note(`drive states: ${snap.states.join(', ') || 'none'}; last ${stateOf(value(0x6041))}`);
    return c.finish();
}

if (require.main === module) {
    const a = args();
    process.exit(checkSnapshot(JSON.parse(fs.readFileSync(a.snapshot, 'utf8')), a));
}

module.exports = { checkSnapshot };
