// The live feed: one WebSocket to /ws, reconnecting with a backoff; it keeps the latest value,
// quality and time of every tag, the active alarms and the PLC status, and tells subscribers.
// While the socket is down every tag reads as comm_lost: the page never shows an old value as live.

const state = {
  tags: new Map(), // name -> { v, q, t }
  alarms: [],
  plc: {},
  linked: false,
};
const listeners = { tags: new Set(), alarms: new Set(), plc: new Set(), link: new Set(), expired: new Set() };
const SESSION_CLOSED = 4401; // the server closes the socket with this code when the session is gone
let socket = null;
let retryMs = 500;
let retryTimer = 0;
let wanted = false;

export function on(kind, fn) {
  listeners[kind].add(fn);
}

function emit(kind, payload) {
  listeners[kind].forEach((fn) => fn(payload));
}

export const linked = () => state.linked;
export const alarms = () => state.alarms;
export const plc = () => state.plc;
// the PLC state as known now: UNKNOWN while the HMI link or the PLC communication is lost
export const plcState = () =>
  state.linked && state.plc.comm !== "comm_lost" ? (state.plc.state ?? "UNKNOWN") : "UNKNOWN";

// { v, q, t } of a tag, with q = "comm_lost" while the HMI link is down
export function sample(name) {
  const s = state.tags.get(name);
  if (!s) return { v: null, q: "comm_lost", t: null };
  return state.linked ? s : { ...s, q: "comm_lost" };
}

export const value = (name) => state.tags.get(name)?.v ?? null;
export const good = (name) => sample(name).q === "good";

function handle(msg) {
  switch (msg.type) {
    case "snapshot":
      state.tags = new Map(Object.entries(msg.tags ?? {}));
      state.alarms = msg.alarms ?? [];
      state.plc = msg.plc ?? {};
      emit("tags", new Set(state.tags.keys()));
      emit("alarms", state.alarms);
      emit("plc", state.plc);
      break;
    case "tags": {
      // a tag with the message's quality and time is sent as { v } alone
      const names = new Set();
      for (const name in msg.tags) {
        const s = msg.tags[name];
        state.tags.set(name, { v: s.v, q: s.q ?? msg.q, t: s.t ?? msg.t });
        names.add(name);
      }
      emit("tags", names);
      break;
    }
    case "alarms":
      state.alarms = msg.alarms;
      emit("alarms", state.alarms);
      break;
    case "plc":
      state.plc = msg.plc;
      emit("plc", state.plc);
      break;
  }
}

function setLinked(up) {
  if (state.linked === up) return;
  state.linked = up;
  emit("link", up);
  emit("tags", new Set(state.tags.keys()));
}

export function connect() {
  wanted = true;
  clearTimeout(retryTimer);
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws`);
  socket.onopen = () => {
    retryMs = 500;
  };
  socket.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.type === "snapshot") setLinked(true);
    handle(msg);
  };
  socket.onclose = (ev) => {
    socket = null;
    setLinked(false);
    if (ev.code === SESSION_CLOSED) {
      wanted = false;
      emit("expired");
    }
    if (!wanted) return;
    retryTimer = setTimeout(connect, retryMs);
    retryMs = Math.min(retryMs * 2, 8000);
  };
}

export function disconnect() {
  wanted = false;
  clearTimeout(retryTimer);
  socket?.close();
}
