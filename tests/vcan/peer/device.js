'use strict';
// node-canopen as a CiA 402 drive on vcan0, for antiswayd to commission: a small drive model (the
// CiA 402 state machine on the controlword, the objects the daemon maps and reads, identity,
// heartbeat producer and consumer) on node-canopen's Device, with more default PDOs than the
// daemon configures: RPDO2..4 also carry the controlword and TPDO3..4 are synchronous, all valid.
// A drive like this is what commissioning must leave safe: an RPDO it does not configure but
// leaves valid would take a controlword from any frame on its COB-ID.
//
//   node device.js --interface vcan0 --node 1 --snapshot DIR --phases commission-only,run
//                  [check-commissioning.js's options]
//
// At the end of each phase (SIGUSR1) it writes DIR/PHASE.json: the whole object dictionary as it
// is then, the SDO requests the drive received (decoded from the frames, in order), the NMT and
// CiA 402 states it went through, the COB-IDs it transmitted and the controlwords it was given,
// and checks it (check-commissioning.js). Prints "peer drive: ready for PHASE" once it listens
// (after its boot-up message). Exit status (at SIGTERM): the worst phase's.

const fs = require('fs');
const path = require('path');
const { Device, Eds, ObjectType, AccessType, DataType } = require('canopen');
const { Bus, frameText } = require('./bus');
const { stateOf } = require('./checks');
const { checkSnapshot } = require('./check-commissioning');

const RW = AccessType.READ_WRITE;
const RO = AccessType.READ_ONLY;
const CONST = AccessType.CONSTANT;

function args() {
    const a = {};
    const argv = process.argv.slice(2);
    for (let i = 0; i < argv.length; i += 2)
        a[argv[i].replace(/^--/, '')] = argv[i + 1];
    for (const k of ['interface', 'node', 'snapshot', 'phases']) {
        if (!a[k])
            throw new Error(`missing --${k}`);
    }
    return a;
}

// The identity of crane-sim's drive (so that config/sim/daemon-sim.yaml commissions it as is),
// with a serial number of its own.
const IDENTITY = { vendorId: 0x00000A5A, productCode: 0x00000402, revisionNumber: 0x00010000, serialNumber: 0x4E4F4445 };

// Default PDOs (communication and mapping), CiA 301's predefined COB-IDs.
const RPDOS = [
    { n: 1, cob: 0x200, type: 1, map: [0x60400010, 0x60710010] }, // controlword, target torque
    { n: 2, cob: 0x300, type: 1, map: [0x60400010, 0x60FF0020] }, // controlword, target velocity
    { n: 3, cob: 0x400, type: 1, map: [0x60400010, 0x60600008] }, // controlword, mode
    { n: 4, cob: 0x500, type: 1, map: [0x60400010] }, //              controlword
];
const TPDOS = [
    { n: 1, cob: 0x180, type: 1, map: [0x60410010, 0x606C0020] }, // statusword, velocity
    { n: 2, cob: 0x280, type: 1, map: [0x60640020, 0x60770010] }, // position, torque
    { n: 3, cob: 0x380, type: 1, map: [0x60410010, 0x60610008] }, // statusword, mode display
    { n: 4, cob: 0x480, type: 1, map: [0x60410010, 0x60640020] }, // statusword, position
];
const MAP_ENTRIES = 8;

function variable(eds, index, name, dataType, accessType, value, pdoMapping = false) {
    return eds.addEntry(index, { parameterName: name, dataType, accessType, defaultValue: value, pdoMapping });
}

function record(eds, index, name, subs) {
    eds.addEntry(index, { objectType: ObjectType.RECORD, parameterName: name });
    for (const [sub, subName, dataType, accessType, value] of subs)
        eds.addSubEntry(index, sub, { parameterName: subName, dataType, accessType, defaultValue: value });
}

function pdo(eds, rx, p, node) {
    const comm = (rx ? 0x1400 : 0x1800) + p.n - 1;
    const subs = [
        [1, 'COB-ID', DataType.UNSIGNED32, RW, p.cob + node],
        [2, 'transmission type', DataType.UNSIGNED8, RW, p.type],
    ];
    if (!rx) {
        subs.push([3, 'inhibit time', DataType.UNSIGNED16, RW, 0]);
        subs.push([5, 'event timer', DataType.UNSIGNED16, RW, 0]);
    }
    record(eds, comm, `${rx ? 'RPDO' : 'TPDO'}${p.n} communication parameter`, subs);
    const mapSubs = [];
    for (let i = 1; i <= MAP_ENTRIES; ++i)
        mapSubs.push([i, `mapped object ${i}`, DataType.UNSIGNED32, RW, p.map[i - 1] || 0]);
    record(eds, comm + 0x200, `${rx ? 'RPDO' : 'TPDO'}${p.n} mapping parameter`, mapSubs);
    // Sub 0 (number of mapped objects) counts the default entries, not the 8 slots.
    eds.getEntry(comm + 0x200)[0].value = p.map.length;
}

function driveEds(node) {
    const eds = new Eds();
    eds.getEntry(0x1000).value = 0x00020192; // CiA 402, servo drive
    eds.setIdentity(IDENTITY);
    variable(eds, 0x1005, 'COB-ID SYNC', DataType.UNSIGNED32, RW, 0x80);
    variable(eds, 0x1006, 'communication cycle period', DataType.UNSIGNED32, RW, 0);
    variable(eds, 0x1008, 'manufacturer device name', DataType.VISIBLE_STRING, CONST, 'node-canopen peer drive');
    variable(eds, 0x1014, 'COB-ID EMCY', DataType.UNSIGNED32, RW, 0x80 + node);
    record(eds, 0x1016, 'consumer heartbeat time', [[1, 'consumer heartbeat time 1', DataType.UNSIGNED32, RW, 0]]);
    variable(eds, 0x1017, 'producer heartbeat time', DataType.UNSIGNED16, RW, 100);
    eds.addSdoServerParameter(0, 0x580 + node, 0x600 + node);
    for (const p of RPDOS)
        pdo(eds, true, p, node);
    for (const p of TPDOS)
        pdo(eds, false, p, node);
    variable(eds, 0x603F, 'error code', DataType.UNSIGNED16, RO, 0, true);
    variable(eds, 0x6040, 'controlword', DataType.UNSIGNED16, RW, 0, true);
    variable(eds, 0x6041, 'statusword', DataType.UNSIGNED16, RO, 0, true);
    variable(eds, 0x605A, 'quick stop option code', DataType.INTEGER16, RW, 2);
    // Modes 0 until the master writes one: commissioning has to set 0x6060 and see it in 0x6061.
    variable(eds, 0x6060, 'modes of operation', DataType.INTEGER8, RW, 0, true);
    variable(eds, 0x6061, 'modes of operation display', DataType.INTEGER8, RO, 0, true);
    variable(eds, 0x6064, 'position actual value', DataType.INTEGER32, RO, 0, true);
    variable(eds, 0x606C, 'velocity actual value', DataType.INTEGER32, RO, 0, true);
    variable(eds, 0x6071, 'target torque', DataType.INTEGER16, RW, 0, true);
    variable(eds, 0x6072, 'max torque', DataType.UNSIGNED16, RW, 1000);
    variable(eds, 0x6076, 'motor rated torque', DataType.UNSIGNED32, RW, 5000);
    variable(eds, 0x6077, 'torque actual value', DataType.INTEGER16, RO, 0, true);
    variable(eds, 0x60B2, 'torque offset', DataType.INTEGER16, RW, 0, true);
    variable(eds, 0x60FF, 'target velocity', DataType.INTEGER32, RW, 0, true);
    variable(eds, 0x6502, 'supported drive modes', DataType.UNSIGNED32, RO, 0x300); // CSV, CST
    return eds;
}

// CiA 402 state machine (IEC 61800-7-201 figure "state machine", transitions 2..12, 15, 16).
// Statusword: the state's bits 0-3, 5, 6, plus bit 4 voltage enabled and bit 9 remote.
const STATUS = {
    'switch on disabled': 0x0040,
    'ready to switch on': 0x0021,
    'switched on': 0x0023,
    'operation enabled': 0x0027,
    'quick stop active': 0x0007,
    'fault': 0x0008,
};

class Drive402 {
    constructor(device, log) {
        this.device = device;
        this.log = log;
        this.state = 'switch on disabled'; // transitions 0, 1 at once: not ready -> disabled
        this.lastControlword = 0;
        this.writeStatus();
        const eds = device.eds;
        eds.getEntry(0x6040).addListener('update', (obj) => this.onControlword(obj.value));
        eds.getEntry(0x6060).addListener('update', (obj) => this.onMode(obj.value));
        eds.getEntry(0x6071).addListener('update', () => this.writeTorque());
    }

    onMode(mode) {
        // Takes effect at once (a real drive may take a while: the master checks 0x6061).
        if (mode === 0 || mode === 9 || mode === 10)
            this.device.eds.getEntry(0x6061).value = mode;
    }

    onControlword(cw) {
        const rising7 = (cw & 0x80) !== 0 && (this.lastControlword & 0x80) === 0;
        this.lastControlword = cw;
        this.log.controlwords.push(cw);
        const s = this.state;
        const is = (mask, value) => (cw & mask) === value;
        const shutdown = is(0x87, 0x06);
        const switchOn = is(0x8F, 0x07);
        const enable = is(0x8F, 0x0F);
        const disableVoltage = is(0x82, 0x00);
        const quickStop = is(0x86, 0x02);
        let next = s;
        if (s === 'fault') {
            if (rising7)
                next = 'switch on disabled'; // 15
        }
        else if (s === 'switch on disabled') {
            if (shutdown)
                next = 'ready to switch on'; // 2
        }
        else if (s === 'ready to switch on') {
            if (switchOn)
                next = 'switched on'; // 3
            else if (enable)
                next = 'operation enabled'; // 3 + 4
            else if (disableVoltage || quickStop)
                next = 'switch on disabled'; // 7
        }
        else if (s === 'switched on') {
            if (enable)
                next = 'operation enabled'; // 4
            else if (shutdown)
                next = 'ready to switch on'; // 6
            else if (disableVoltage || quickStop)
                next = 'switch on disabled'; // 10
        }
        else if (s === 'operation enabled') {
            if (switchOn)
                next = 'switched on'; // 5
            else if (shutdown)
                next = 'ready to switch on'; // 8
            else if (disableVoltage)
                next = 'switch on disabled'; // 9
            else if (quickStop)
                next = 'quick stop active'; // 11
        }
        else if (s === 'quick stop active') {
            if (disableVoltage)
                next = 'switch on disabled'; // 12
        }
        this.enter(next);
    }

    // At a SYNC: a quick stop (option 2) of a drive at rest is complete at once (transition 12).
    onSync() {
        if (this.state === 'quick stop active')
            this.enter('switch on disabled');
    }

    fault(code) {
        if (this.state === 'fault')
            return;
        this.device.eds.getEntry(0x603F).raw = Buffer.from([code & 0xFF, code >> 8]);
        this.device.eds.setErrorRegister({ generic: true, communication: true });
        try {
            this.device.emcy.write(code); // node-canopen's write({code}) form drops the code
        }
        catch (e) {
            this.log.events.push(`EMCY not sent: ${e.message}`);
        }
        this.enter('fault');
    }

    enter(state) {
        if (state === this.state)
            return;
        this.log.states.push(`${this.state} -> ${state}`);
        this.state = state;
        this.writeStatus();
        this.writeTorque();
    }

    writeStatus() {
        this.device.eds.getEntry(0x6041).value = STATUS[this.state] | 0x0010 | 0x0200;
    }

    writeTorque() {
        const t = this.state === 'operation enabled' ? this.device.eds.getEntry(0x6071).value : 0;
        this.device.eds.getEntry(0x6077).value = t;
    }
}

function dumpEds(eds) {
    const out = {};
    const value = (obj) => (typeof obj.value === 'bigint' ? obj.value.toString() : obj.value);
    for (const [key, entry] of eds.entries()) {
        const index = parseInt(key, 16);
        if (index < 0x1000)
            continue; // data type definitions
        const name = '0x' + key.toUpperCase();
        if (entry.subNumber) {
            const subs = {};
            for (let s = 0; s < 256; ++s) {
                const sub = entry.at(s);
                if (sub !== undefined)
                    subs[s] = value(sub);
            }
            out[name] = subs;
        }
        else {
            out[name] = value(entry);
        }
    }
    return out;
}

// SDO requests to this node as frames: the download's value (expedited) or the upload's object.
function decodeSdoRequest(f) {
    const ccs = f.data[0] >> 5;
    const index = f.data.readUInt16LE(1);
    const sub = f.data[3];
    const obj = `0x${index.toString(16).toUpperCase().padStart(4, '0')}:${sub.toString(16).toUpperCase().padStart(2, '0')}`;
    if (ccs === 1 && (f.data[0] & 0x02)) {
        const n = (f.data[0] & 0x01) ? 4 - ((f.data[0] >> 2) & 0x03) : 4;
        return { op: 'write', object: obj, value: f.data.readUIntLE(4, n), bytes: n };
    }
    if (ccs === 2)
        return { op: 'read', object: obj };
    return { op: `ccs ${ccs}`, frame: frameText(f) };
}

// One fresh drive (boot-up, default dictionary) on the bus, with its log; stop() detaches it.
function startDrive(bus, node) {
    const device = new Device({ id: node, eds: driveEds(node) });
    const log = { sdo: [], nmt: [], states: [], controlwords: [], rpdo1Controlwords: [], transmitted: {}, events: [] };
    const detach = [];
    detach.push(bus.listen((f) => {
        if (f.id === 0x600 + node && f.data.length === 8)
            log.sdo.push(decodeSdoRequest(f));
        if (f.id === 0x200 + node && f.data.length >= 2)
            log.rpdo1Controlwords.push(f.data.readUInt16LE(0));
    }));
    device.addListener('message', (m) => {
        const id = '0x' + m.id.toString(16).toUpperCase();
        log.transmitted[id] = (log.transmitted[id] || 0) + 1;
    });
    detach.push(bus.attach(device));
    const drive = new Drive402(device, log);
    // node-canopen copies RPDO data into the mapped objects' buffers in place, which fires no
    // 'update' on them (an SDO write does): the controlword from an RPDO arrives as the Pdo
    // module's 'pdo' event (only when a mapped value changed).
    device.pdo.addListener('pdo', (pdo) => {
        if (pdo.dataObjects.some((o) => o.index === 0x6040))
            drive.onControlword(device.eds.getEntry(0x6040).value);
    });
    device.nmt.addListener('changeState', (st) => log.nmt.push(st));
    device.nmt.addListener('timeout', (id) => {
        log.events.push(`heartbeat of node ${id} lost`);
        drive.fault(0x8130);
    });
    // SYNC from the frames themselves (node-canopen's Sync module emits it only as a consumer
    // configured by 0x1005's bits); the TPDOs go out on it by node-canopen's Pdo module.
    detach.push(bus.listen((f) => {
        if (f.id === 0x080)
            drive.onSync();
    }));
    device.start();
    // CiA 301 boot-up (node-canopen's Nmt enters pre-operational without sending it).
    bus.send(0x700 + node, Buffer.from([0x00]));
    // A copy: stopping the device afterwards still appends to the log (NMT -> initialising).
    const snapshot = () => JSON.parse(JSON.stringify(
        { od: dumpEds(device.eds), ...log, state402: drive.state, nmtState: device.nmt.state }));
    const stop = () => {
        device.stop();
        for (const d of detach)
            d();
    };
    return { snapshot, stop };
}

// Phases: each SIGUSR1 ends one (snapshot DIR/PHASE.json, checked by check-commissioning.js,
// "peer drive: PHASE status N"), then a fresh drive boots for the next; SIGTERM ends the run.
// One process for all phases: node's start-up under the VM's emulation takes a minute.
function main() {
    const a = args();
    const node = parseInt(a.node, 10);
    const phases = (a.phases || 'commission-only').split(',');
    const bus = new Bus(a.interface);
    let drive = startDrive(bus, node);
    let phase = 0;
    console.log(`peer drive: ready for ${phases[phase]}`);
    let worst = 0;
    process.on('SIGUSR1', () => {
        const name = phases[phase] || `phase${phase}`;
        const snap = drive.snapshot();
        drive.stop();
        fs.writeFileSync(path.join(a.snapshot, `${name}.json`), JSON.stringify(snap, null, 1));
        const status = checkSnapshot(snap, { ...a, phase: name });
        worst = Math.max(worst, status);
        console.log(`peer drive: ${name} status ${status}`);
        phase += 1;
        drive = startDrive(bus, node);
        console.log(`peer drive: ready for ${phases[phase] || 'nothing more'}`);
    });
    const finish = () => {
        drive.stop();
        bus.close();
        process.exit(worst);
    };
    process.on('SIGTERM', finish);
    process.on('SIGINT', finish);
}

if (require.main === module)
    main();

module.exports = { driveEds, Drive402 };
