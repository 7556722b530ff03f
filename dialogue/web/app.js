// The tablet page: the robot's object and dialogue, live over the server's WebSocket;
// the tutor answers by voice (the browser's speech recognition, n-best) or by text.
(function () {
  "use strict";
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  if (params.get("token")) sessionStorage.setItem("robot-token", params.get("token"));
  const token = sessionStorage.getItem("robot-token");
  const headers = { "Content-Type": "application/json" };
  if (token) headers["Authorization"] = "Bearer " + token;
  const page = { seq: 0, session: null, state: null, ws: null, live: false, lines: 0 };
  window.robotPage = page;

  function say(text) {
    if (!$("voice").checked || !text || !("speechSynthesis" in window)) return;
    try {
      const u = new SpeechSynthesisUtterance(text);
      u.lang = "en-US";
      window.speechSynthesis.speak(u);
    } catch (e) { /* no voice: the text is on the screen */ }
  }

  function showError(text) { $("error").textContent = text || ""; }

  function addLine(line, live) {
    const list = $("dialogue");
    let li = null;
    if ((line.speaker === "T" || line.speaker === "L") && line.text) {
      li = document.createElement("li");
      li.className = line.speaker;
      const who = document.createElement("span");
      who.className = "who";
      who.textContent = line.speaker === "L" ? "Robot:" : "You:";
      li.appendChild(who);
      li.appendChild(document.createTextNode(line.text));
      if (line.speaker === "L" && live) say(line.text);
    } else if (line.event === "meet") {
      li = document.createElement("li");
      li.className = "event";
      const p = line.perception || {};
      li.textContent = "— a new object: " + (line.object || "") +
        (p.label ? " (looks like " + p.label + ", " + Math.round(100 * p.confidence) + "%)" : "") + " —";
    } else if (line.event === "close" && line.outcome && line.outcome.learned) {
      li = document.createElement("li");
      li.className = "event";
      li.textContent = "— learned: " + line.outcome.learned + " —";
    }
    if (li) { list.appendChild(li); page.lines += 1; list.scrollTop = list.scrollHeight; }
  }

  function showState(state) {
    if (!state) return;
    page.state = state;
    page.session = state.session;
    const o = state.object;
    const status = o
      ? `object ${o.number} of ${o.total} | threshold ${state.threshold.toFixed(2)} | cost so far ${state.cost} | knows ${state.labels.length} label(s)`
      : (state.done ? "every object has been met" : "no object");
    $("status").textContent = status;
    $("next").classList.toggle("ready", !!(o && o.finished));
    $("next").disabled = !o && state.done;
    const thumbs = $("thumbs");
    const key = o ? o.id + "|" + o.images.join(",") : "";
    if (thumbs.dataset.key !== key) {
      thumbs.dataset.key = key;
      thumbs.textContent = "";
      const images = o ? o.images : [];
      const withToken = (u) => (token ? u + "?token=" + encodeURIComponent(token) : u);
      $("view").src = images.length ? withToken(images[0]) : "";
      images.forEach((url, i) => {
        const t = document.createElement("img");
        t.src = withToken(url);
        t.alt = "view " + (i + 1);
        if (i === 0) t.className = "on";
        t.onclick = () => {
          $("view").src = t.src;
          thumbs.querySelectorAll("img").forEach((x) => x.classList.toggle("on", x === t));
        };
        thumbs.appendChild(t);
      });
    }
    $("seen").textContent = o
      ? (o.label ? `I think it is: ${o.label} (${Math.round(100 * o.confidence)}%)` : "I do not know this yet") +
        (o.trusted ? " — sure enough not to ask" : "") + (o.finished ? " — done; next object when you like" : "")
      : "";
  }

  async function catchUp() {
    const r = await fetch("/v1/log?since=" + page.seq, { headers });
    if (!r.ok) return;
    const body = await r.json();
    if (body.seq > page.seq) {
      body.lines.forEach((l) => addLine(l, false));
      page.seq = body.seq;
    }
  }

  function onLog(msg) {
    if (msg.seq <= page.seq) return;           // already shown
    if (msg.since > page.seq) { catchUp(); return; }  // a gap: fetch it
    msg.lines.forEach((l) => addLine(l, true));
    page.seq = msg.seq;
    showState(msg.state);
  }

  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const q = new URLSearchParams({ since: String(page.seq) });
    if (token) q.set("token", token);
    const ws = new WebSocket(`${proto}//${location.host}/v1/ws?${q}`);
    page.ws = ws;
    ws.onopen = () => { page.live = true; $("connection").textContent = "live"; $("connection").className = ""; };
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      if (msg.type === "hello") {
        if (page.session && msg.session !== page.session) { $("dialogue").textContent = ""; page.seq = 0; }
        if (msg.lines && msg.seq > page.seq) { msg.lines.forEach((l) => addLine(l, false)); page.seq = msg.seq; }
        showState(msg.state);
      } else if (msg.type === "log") {
        onLog(msg);
      } else if (msg.type === "error") {
        showError(msg.detail);
      }
    };
    ws.onclose = () => {
      page.live = false;
      $("connection").textContent = "offline";
      $("connection").className = "offline";
      setTimeout(connect, 1000);               // the session survives: reconnect and catch up
    };
  }

  // The object on the screen: a turn about it is refused (409) if another client has moved the robot on.
  function shownObject() { return page.state && page.state.object ? page.state.object.id : undefined; }

  async function post(path, body) {
    showError("");
    try {
      const r = await fetch(path, { method: "POST", headers, body: JSON.stringify(body) });
      const out = await r.json();
      if (!r.ok) { showError(out.detail || out.error || ("error " + r.status)); return null; }
      if (!page.live) { await catchUp(); showState(out.state); }
      return out;
    } catch (e) {
      showError("the robot's server cannot be reached");
      return null;
    }
  }

  $("say").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const text = $("text").value.trim();
    if (!text) return;
    $("text").value = "";
    await post("/v1/turn", { text, session: page.session, object: shownObject() });
  });
  $("next").addEventListener("click", () => post("/v1/next", { session: page.session, object: shownObject() }));

  // The microphone: the browser's recogniser (Google's on Android's Chrome, as on the paper's robot)
  const Recognition = window.SpeechRecognition || window.webkitSpeechRecognition;
  if (!Recognition) {
    $("mic").disabled = true;
    $("mic").title = "this browser has no speech recognition: type instead";
  } else {
    let rec = null;
    $("mic").addEventListener("click", () => {
      if (rec) { rec.stop(); return; }
      rec = new Recognition();
      rec.lang = "en-US";
      rec.maxAlternatives = 5;
      rec.interimResults = false;
      $("mic").classList.add("listening");
      rec.onresult = (ev) => {
        const result = ev.results[ev.results.length - 1];
        const hypotheses = [];
        for (let i = 0; i < result.length; i++) {
          const c = result[i].confidence;
          hypotheses.push({ transcript: result[i].transcript.trim(),
                            confidence: typeof c === "number" && c > 0 ? Math.min(1, c) : null });
        }
        if (hypotheses.length) post("/v1/turn", { hypotheses, session: page.session, object: shownObject() });
      };
      rec.onerror = (ev) => showError("speech recognition: " + (ev.error || "failed") + " — type instead");
      rec.onend = () => { $("mic").classList.remove("listening"); rec = null; };
      rec.start();
    });
  }

  fetch("/v1/state", { headers }).then((r) => r.json()).then((s) => { if (s.session) showState(s); }).catch(() => {});
  connect();
})();
