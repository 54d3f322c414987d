// The browser page of `ccgdialog serve`: a chat with the robot, the study's cards and the
// Q1-Q4 survey after each dialog. Plain JavaScript, no framework, no build step.
//
// Everything the robot or a person says is data: it goes into the page with textContent,
// never as HTML (a name a user teaches the robot could be "<img onerror=...>").
"use strict";

(function () {
  const DEFAULT_SCALE = ["strongly disagree", "disagree", "neither agree nor disagree", "agree", "strongly agree"];

  const $ = (id) => document.getElementById(id);
  const el = {
    trial: $("trial"),
    newDialog: $("new-dialog"),
    intro: $("intro"),
    items: $("items"),
    people: $("people"),
    rooms: $("rooms"),
    roomsTitle: $("rooms-title"),
    chat: $("chat"),
    transcript: $("transcript"),
    robotLive: $("robot-live"),
    status: $("status"),
    error: $("error"),
    chatForm: $("chat-form"),
    input: $("chat-input"),
    send: $("send"),
    speak: $("speak"),
    speakNote: $("speak-note"),
    survey: $("survey"),
    surveyForm: $("survey-form"),
    questions: $("questions"),
    intendedItem: $("intended-item"),
    intendedRecipient: $("intended-recipient"),
    surveyError: $("survey-error"),
    surveySubmit: $("survey-submit"),
    finish: $("finish"),
    finishTitle: $("finish-title"),
    finishText: $("finish-text"),
    nextTrial: $("next-trial"),
  };

  const participant = new URLSearchParams(window.location.search).get("participant");
  const state = {
    study: null,     // GET /api/study
    session: null,   // current session id
    trial: null,
    trials: null,
    done: false,
    busy: false,
    busyMessage: "",
    queue: [],       // lines sent while the robot was thinking: each goes after the robot's answer
    generation: 0,   // startSession calls so far: an older one's late answer is dropped
    maxChars: 0,     // the longest line the robot hears (GET /api/study), 0: unknown
    speech: null,    // {enabled, max_seconds, field} of GET /api/study: the server hears recordings
  };

  // A reload (or a phone's browser dropping the tab) must not cost a participant a trial: the
  // open dialog is remembered for this tab and taken up again from GET /api/sessions/{id}.
  const MEMORY_KEY = "ccgdialog.session." + (participant || "-");

  function remember() {
    try {
      window.sessionStorage.setItem(MEMORY_KEY, JSON.stringify(
        { session: state.session, trial: state.trial, trials: state.trials }));
    } catch (e) {
      // Storage may be off (private mode): a reload then starts a new dialog.
    }
  }

  function forget() {
    try {
      window.sessionStorage.removeItem(MEMORY_KEY);
    } catch (e) {
      // See remember().
    }
  }

  function remembered() {
    try {
      const value = JSON.parse(window.sessionStorage.getItem(MEMORY_KEY) || "null");
      return value && typeof value.session === "string" ? value : null;
    } catch (e) {
      return null;
    }
  }

  // -- talking to the server --------------------------------------------------------------

  class ApiError extends Error {
    constructor(message, status) {
      super(message);
      this.status = status;
    }
  }

  // A FormData body (a spoken turn's recording) goes as multipart/form-data, with the boundary
  // the browser chooses; anything else as JSON.
  async function api(method, path, body) {
    const options = { method, headers: { Accept: "application/json" } };
    if (body instanceof FormData) {
      options.body = body;
    } else if (body !== undefined) {
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(body);
    }
    let response;
    try {
      response = await fetch(path, options);
    } catch (e) {
      throw new ApiError("The robot's server cannot be reached. Check your connection and try again.", 0);
    }
    let data = null;
    try {
      data = await response.json();
    } catch (e) {
      data = null;
    }
    if (!response.ok) {
      const message = data && typeof data.error === "string" && data.error
        ? data.error
        : "The server answered with status " + response.status + ".";
      throw new ApiError(message, response.status);
    }
    return data;
  }

  // -- small view helpers -----------------------------------------------------------------

  function showError(node, message) {
    node.textContent = message || "";
  }

  function setBusy(busy, message) {
    state.busy = busy;
    state.busyMessage = busy ? message : "";
    // On the transcript, not the whole section: the status line outside it is still announced.
    el.transcript.setAttribute("aria-busy", busy ? "true" : "false");
    el.status.classList.toggle("busy", busy);
    showStatus();
    // The person may type (and send) while the robot thinks: what is sent then waits in the queue
    // and goes after the robot's answer. Only an ended dialog closes the input.
    const closed = !busy && (state.done || state.session === null);
    el.input.readOnly = false;
    el.input.disabled = closed;
    el.send.disabled = closed;
    updateSpeak();
  }

  function showStatus() {
    let text = state.busyMessage || (mic.recording !== null ? LISTENING : "");
    if (state.queue.length === 1) {
      text += " Your message \u201c" + state.queue[0] + "\u201d will be sent when the robot has answered.";
    } else if (state.queue.length > 1) {
      text += " Your " + state.queue.length + " messages will be sent one by one when the robot has answered.";
    }
    el.status.textContent = text.trim();
  }

  // After the robot's answer: the next line sent meanwhile goes now (or, if the dialog ended, the
  // person is told which lines were not sent, word for word).
  function sendQueued() {
    if (state.queue.length === 0) return;
    if (state.done || state.session === null) {
      const left = state.queue.splice(0);
      showError(el.error, "The dialog ended before this was sent: " + left.join(" / "));
      return;
    }
    sendLine(state.queue.shift());
  }

  // The server says this dialog is over (a 409 to a turn): the lines queued are reported as not
  // sent, and the page goes on with the survey.
  async function dialogOver() {
    state.done = true;
    setBusy(false);
    sendQueued();
    await refreshCards();
    showSurvey();
  }

  function addLine(who, text) {
    const li = document.createElement("li");
    li.className = "line " + who;
    const speaker = document.createElement("span");
    speaker.className = "speaker";
    speaker.textContent = who === "robot" ? "Robot" : "You";
    const colon = document.createElement("span");
    colon.className = "visually-hidden";
    colon.textContent = ": "; // read as "Robot: ...", shown as a heading line
    speaker.append(colon);
    const said = document.createElement("span");
    said.className = "said";
    said.textContent = text;
    li.append(speaker, said);
    el.transcript.append(li);
    el.transcript.scrollTop = el.transcript.scrollHeight;
    if (who === "robot") {
      // A separate polite live region reads the robot's line once, without repeating the
      // participant's own words back to them.
      el.robotLive.textContent = "";
      window.setTimeout(() => { el.robotLive.textContent = "Robot: " + text; }, 50);
    }
    return li;
  }

  // The robot's words for a line over its limit (the server says the same), or null. Counted in
  // characters as the server counts them (code points, not UTF-16 units).
  function tooLong(text) {
    const limit = state.maxChars;
    if (!limit || [...text].length <= limit) return null;
    return "That is too long for me: at most " + limit + " characters, please say it in fewer words.";
  }

  function fillCards(list, cards) {
    list.replaceChildren();
    // Sorted by name: the server's order (known ones first?) must not hint at which names
    // the robot does not know yet.
    const sorted = [...cards].sort((a, b) => String(a.name).localeCompare(String(b.name)));
    for (const card of sorted) {
      const li = document.createElement("li");
      li.className = "card";
      const badge = document.createElement("span");
      badge.className = "badge";
      badge.setAttribute("aria-hidden", "true");
      badge.textContent = String(card.name).charAt(0).toUpperCase();
      const name = document.createElement("span");
      name.className = "name";
      name.textContent = card.name;
      li.append(badge, name);
      list.append(li);
    }
    return sorted;
  }

  function fillSelect(select, cards, none) {
    select.replaceChildren();
    const empty = document.createElement("option");
    empty.value = "";
    empty.textContent = none;
    select.append(empty);
    for (const card of cards) {
      const option = document.createElement("option");
      option.value = card.id;
      option.textContent = card.name;
      select.append(option);
    }
  }

  function buildSurvey(questions, scale) {
    const last = scale.length - 1;
    $("survey-help").textContent = "How much do you agree with each statement? 0 means " + scale[0]
      + ", " + last + " means " + scale[last] + ".";
    el.questions.replaceChildren();
    questions.forEach((question, index) => {
      const n = index + 1;
      const fieldset = document.createElement("fieldset");
      fieldset.className = "question";
      fieldset.id = "q" + n + "-group";
      const legend = document.createElement("legend");
      legend.textContent = "Q" + n + ". " + question;
      fieldset.append(legend);
      const options = document.createElement("div");
      options.className = "scale";
      scale.forEach((word, value) => {
        const id = "q" + n + "-" + value;
        const label = document.createElement("label");
        label.className = "choice";
        label.htmlFor = id;
        const radio = document.createElement("input");
        radio.type = "radio";
        radio.name = "q" + n;
        radio.id = id;
        radio.value = String(value);
        const text = document.createElement("span");
        text.textContent = value + " " + word;
        label.append(radio, text);
        options.append(label);
      });
      fieldset.append(options);
      el.questions.append(fieldset);
    });
  }

  function resetSurvey() {
    el.surveyForm.reset();
    showError(el.surveyError, "");
    el.surveySubmit.disabled = false;
  }

  // -- speaking -----------------------------------------------------------------------------
  //
  // The microphone button records with MediaRecorder, decodes the recording, resamples it to
  // 16 kHz mono with an OfflineAudioContext and sends it as a PCM16 WAV file, the form field the
  // server names (GET /api/study: speech.field). The recording stops when the button is pressed
  // again, after a pause once speech was heard (the energy of the signal, read from an
  // AnalyserNode), or at the server's longest recording.

  const RATE = 16000;           // what the recognizer hears
  const SPEECH_RMS = 0.02;      // a frame louder than this (about -34 dB of full scale) is speech
  const PAUSE_MS = 1200;        // this long quiet after speech ends the recording
  const NOTHING_MS = 8000;      // this long without speech ends it with nothing sent
  const LISTENING = "Listening ... speak now; press Stop when you have finished (a pause stops it too).";
  const mic = { recording: null };

  // Why this browser cannot record here, or null.
  function microphoneProblem() {
    if (!window.isSecureContext) {
      return "Speaking needs a secure page (https, or this computer's own address); please type instead.";
    }
    if (!navigator.mediaDevices || typeof navigator.mediaDevices.getUserMedia !== "function"
        || typeof window.MediaRecorder !== "function") {
      return "This browser cannot record sound here; please type instead.";
    }
    if (!(window.AudioContext || window.webkitAudioContext) || typeof window.OfflineAudioContext !== "function") {
      return "This browser cannot convert a recording; please type instead.";
    }
    return null;
  }

  // The button where the server hears speech and the browser has a microphone; else (with a
  // browser that cannot record) a line saying to type.
  async function setUpMicrophone(speech) {
    el.speak.hidden = true;
    el.speakNote.hidden = true;
    state.speech = speech && speech.enabled ? speech : null;
    if (state.speech === null) return; // the server hears typed lines only: nothing to offer
    let problem = microphoneProblem();
    if (problem === null) {
      try {
        const devices = await navigator.mediaDevices.enumerateDevices();
        if (!devices.some((d) => d.kind === "audioinput")) problem = "No microphone was found; please type instead.";
      } catch (e) {
        problem = "The microphone cannot be found here; please type instead.";
      }
    }
    if (problem !== null) {
      state.speech = null;
      el.speakNote.textContent = problem;
      el.speakNote.hidden = false;
      return;
    }
    el.speak.hidden = false;
    updateSpeak();
  }

  function updateSpeak() {
    const recording = mic.recording !== null;
    el.speak.textContent = recording ? "Stop" : "Speak";
    el.speak.setAttribute("aria-label", recording ? "Stop recording and send what you said" : "Speak to the robot");
    el.speak.classList.toggle("recording", recording);
    el.speak.disabled = !recording && (state.speech === null || state.busy || state.done || state.session === null);
  }

  async function toggleRecording() {
    if (mic.recording !== null) {
      mic.recording.stop();
      return;
    }
    if (state.speech === null || state.busy || state.done || state.session === null) return;
    showError(el.error, "");
    let stream;
    try {
      // The raw signal: the browser's echo cancellation, noise suppression and gain control
      // change speech in ways the recognizer was not trained on (docs/speech.md has the numbers).
      stream = await navigator.mediaDevices.getUserMedia({
        audio: { echoCancellation: false, noiseSuppression: false, autoGainControl: false },
      });
    } catch (e) {
      showError(el.error, "The microphone could not be opened (" + (e && e.name ? e.name : e) + "); please type instead.");
      return;
    }
    const session = state.session;
    try {
      mic.recording = record(stream, Number(state.speech.max_seconds) || 20);
    } catch (e) { // a browser whose MediaRecorder takes no stream of this device
      for (const track of stream.getTracks()) track.stop();
      showError(el.error, "The microphone could not be recorded (" + (e && e.name ? e.name : e) + "); please type instead.");
      return;
    }
    updateSpeak();
    showStatus();
    const result = await mic.recording.done;
    mic.recording = null;
    updateSpeak();
    showStatus();
    if (result.wav !== null && state.session === session && !state.done) {
      await sendSpoken(result.wav);
    } else {
      if (result.problem) showError(el.error, result.problem);
      el.speak.focus();
      sendQueued();
    }
  }

  // Records ``stream`` until stop() (or a pause, or maxSeconds); done resolves to
  // {wav: Blob or null, problem: a sentence or null}.
  function record(stream, maxSeconds) {
    const recorder = new MediaRecorder(stream);
    const chunks = [];
    const context = new (window.AudioContext || window.webkitAudioContext)();
    const analyser = context.createAnalyser();
    analyser.fftSize = 2048;
    context.createMediaStreamSource(stream).connect(analyser);
    const frame = new Float32Array(analyser.fftSize);
    const started = performance.now();
    let spoke = false;
    let quietSince = null;
    let cancelled = false;
    let problem = null;
    let timer = null;

    const stop = () => {
      if (recorder.state !== "inactive") recorder.stop();
    };
    const done = new Promise((resolve) => {
      recorder.ondataavailable = (event) => {
        if (event.data && event.data.size > 0) chunks.push(event.data);
      };
      recorder.onstop = async () => {
        window.clearInterval(timer);
        for (const track of stream.getTracks()) track.stop();
        let wav = null;
        try {
          if (!cancelled && problem === null && chunks.length > 0) {
            wav = await toWav(new Blob(chunks, { type: recorder.mimeType || "audio/webm" }), context);
          }
        } catch (e) {
          problem = "The recording could not be converted (" + (e && e.name ? e.name : e) + "); please type instead.";
        } finally {
          context.close();
        }
        resolve({ wav, problem });
      };
    });
    timer = window.setInterval(() => {
      analyser.getFloatTimeDomainData(frame);
      let sum = 0;
      for (const x of frame) sum += x * x;
      const loud = Math.sqrt(sum / frame.length) > SPEECH_RMS;
      const now = performance.now();
      if (loud) {
        spoke = true;
        quietSince = null;
      } else if (spoke) {
        if (quietSince === null) quietSince = now;
        else if (now - quietSince >= PAUSE_MS) stop();
      } else if (now - started >= NOTHING_MS) {
        problem = "Nothing was heard: press Speak and talk, or type your message.";
        stop();
      }
      if (now - started >= maxSeconds * 1000 - 250) stop(); // the server refuses a longer recording
    }, 50);
    recorder.start();
    return { done, stop, cancel: () => { cancelled = true; stop(); } };
  }

  // A recording (any format the browser decodes) as a 16 kHz mono PCM16 WAV file.
  async function toWav(blob, context) {
    const decoded = await context.decodeAudioData(await blob.arrayBuffer());
    const frames = Math.max(1, Math.ceil(decoded.duration * RATE));
    // One output channel: the source's channels are mixed down to it.
    const offline = new OfflineAudioContext(1, frames, RATE);
    const source = offline.createBufferSource();
    source.buffer = decoded;
    source.connect(offline.destination);
    source.start();
    const rendered = await offline.startRendering();
    return wavFile(rendered.getChannelData(0), RATE);
  }

  // Float samples in [-1, 1] as a WAV file: RIFF header, then little-endian 16-bit PCM.
  function wavFile(samples, rate) {
    const bytes = new ArrayBuffer(44 + 2 * samples.length);
    const view = new DataView(bytes);
    const ascii = (offset, text) => {
      for (let i = 0; i < text.length; i++) view.setUint8(offset + i, text.charCodeAt(i));
    };
    ascii(0, "RIFF");
    view.setUint32(4, 36 + 2 * samples.length, true);
    ascii(8, "WAVE");
    ascii(12, "fmt ");
    view.setUint32(16, 16, true);        // the size of the fmt chunk
    view.setUint16(20, 1, true);         // PCM
    view.setUint16(22, 1, true);         // mono
    view.setUint32(24, rate, true);
    view.setUint32(28, 2 * rate, true);  // bytes a second
    view.setUint16(32, 2, true);         // bytes a frame
    view.setUint16(34, 16, true);        // bits a sample
    ascii(36, "data");
    view.setUint32(40, 2 * samples.length, true);
    for (let i = 0; i < samples.length; i++) {
      const x = Math.max(-1, Math.min(1, samples[i]));
      view.setInt16(44 + 2 * i, Math.round(x < 0 ? x * 0x8000 : x * 0x7fff), true);
    }
    return new Blob([bytes], { type: "audio/wav" });
  }

  // What the robot heard, under its reply: "heard: ..." with the confidence.
  function showHeard(li, heard, reply) {
    const span = document.createElement("span");
    span.className = "heard";
    span.textContent = heard && heard.text
      ? "heard: " + heard.text + " (confidence " + Number(heard.confidence).toFixed(2) + ")"
      : "heard: nothing";
    li.append(span);
    window.setTimeout(() => { el.robotLive.textContent = span.textContent + ". Robot: " + reply; }, 60);
  }

  async function sendSpoken(wav) {
    showError(el.error, "");
    const mine = addLine("user", "(speaking ...)");
    mine.classList.add("pending", "spoken");
    setBusy(true, "The robot is listening to what you said ...");
    const session = state.session;
    const form = new FormData();
    form.append(state.speech.field || "audio", wav, "turn.wav");
    try {
      const data = await api("POST", "/api/sessions/" + encodeURIComponent(session) + "/turns", form);
      if (state.session !== session) return;
      mine.classList.remove("pending");
      const heard = data.heard || null;
      mine.querySelector(".said").textContent = heard && heard.text ? heard.text : "(nothing heard)";
      state.done = Boolean(data.done);
      if (state.done) await refreshCards();
      setBusy(false);
      showHeard(addLine("robot", data.text), heard, data.text);
      if (state.done) {
        sendQueued();
        showSurvey();
      } else {
        el.speak.focus();
        sendQueued();
      }
    } catch (e) {
      if (state.session !== session) return;
      mine.remove(); // the server did not take the recording: nothing is shown as said
      setBusy(false);
      showError(el.error, e.message);
      if (e.status === 409) {
        await dialogOver();
        return;
      }
      el.speak.focus();
      sendQueued();
    }
  }

  // -- the flow ---------------------------------------------------------------------------

  function showCards(study) {
    const cards = study.cards || { items: [], people: [] };
    const items = fillCards(el.items, cards.items || []);
    const people = fillCards(el.people, cards.people || []);
    // Rooms where the domain has them (a request may go to a room); none: the heading goes too.
    const rooms = fillCards(el.rooms, cards.rooms || []);
    el.rooms.hidden = el.roomsTitle.hidden = rooms.length === 0;
    fillSelect(el.intendedItem, items, "(not sure / prefer not to say)");
    fillSelect(el.intendedRecipient, people, "(not sure / prefer not to say)");
  }

  async function loadStudy() {
    const study = await api("GET", "/api/study");
    state.study = study;
    state.maxChars = Number.isInteger(study.max_input_chars) ? study.max_input_chars : 0;
    await setUpMicrophone(study.speech);
    showCards(study);
    const questions = Array.isArray(study.questions) ? study.questions : [];
    const scale = Array.isArray(study.scale) && study.scale.length ? study.scale : DEFAULT_SCALE;
    buildSurvey(questions, scale);
  }

  // Without a study the cards are the KB's items and people, which a dialog may just have grown
  // (a name it learned): read them again before the survey asks which ones were meant. A study's
  // cards are fixed, so this changes nothing there.
  async function refreshCards() {
    try {
      const study = await api("GET", "/api/study");
      state.study = study;
      showCards(study);
    } catch (e) {
      // The cards shown stay; the survey still works with them.
    }
  }

  function showTrial() {
    if (state.trial && state.trials) {
      el.trial.textContent = "Dialog " + state.trial + " of " + state.trials;
      el.trial.hidden = false;
    } else {
      el.trial.hidden = true;
    }
  }

  async function startSession() {
    const generation = ++state.generation;
    if (mic.recording !== null) mic.recording.cancel(); // what was said was for the dialog before
    state.queue = []; // lines queued for the dialog before
    state.session = null;
    state.done = false;
    el.transcript.replaceChildren();
    showError(el.error, "");
    el.survey.hidden = true;
    el.finish.hidden = true;
    resetSurvey();
    setBusy(true, "The robot is getting ready ...");
    try {
      const body = participant ? { participant } : { agent: "dual-track" };
      const data = await api("POST", "/api/sessions", body);
      if (generation !== state.generation) return;
      state.session = data.session;
      state.trial = data.trial ?? null;
      state.trials = data.trials ?? null;
      remember();
      showTrial();
      setBusy(false);
      addLine("robot", data.text);
      el.input.focus();
      sendQueued();
    } catch (e) {
      if (generation !== state.generation) return;
      setBusy(false);
      if (participant && e.status === 409) {
        finish("You have already taken part in every dialog of this study. Thank you!", false);
      } else {
        showError(el.error, "The dialog could not start: " + e.message);
        if (!participant) el.newDialog.focus();
      }
    }
  }

  async function sendTurn(event) {
    event.preventDefault();
    const text = el.input.value.trim();
    if (!text) {
      if (!state.busy) showError(el.error, "Type a message first.");
      el.input.focus();
      return;
    }
    if (state.busy || mic.recording !== null) {
      // The robot is still thinking (or listening): keep the line and send it after the answer.
      state.queue.push(text);
      el.input.value = "";
      showStatus();
      el.input.focus();
      return;
    }
    if (state.done || state.session === null) return;
    el.input.value = "";
    await sendLine(text);
  }

  async function sendLine(text) {
    showError(el.error, "");
    const refusal = tooLong(text);
    if (refusal !== null) {
      // Not sent, so not shown as sent: the line stays in the box to be shortened.
      showError(el.error, refusal);
      const since = el.input.value.trim();
      el.input.value = since ? text + " " + since : text;
      el.input.focus();
      sendQueued();
      return;
    }
    const mine = addLine("user", text);
    mine.classList.add("pending");
    setBusy(true, "The robot is thinking ...");
    const session = state.session;
    try {
      const data = await api("POST", "/api/sessions/" + encodeURIComponent(session) + "/turns", { text });
      if (state.session !== session) return; // "New dialog" was pressed meanwhile
      mine.classList.remove("pending");
      state.done = Boolean(data.done);
      if (state.done) await refreshCards();
      setBusy(false);
      addLine("robot", data.text);
      if (state.done) {
        sendQueued(); // says what could not be sent any more
        showSurvey();
      } else {
        el.input.focus();
        sendQueued();
      }
    } catch (e) {
      if (state.session !== session) return;
      mine.remove(); // the server did not take the line: it is not shown as said
      setBusy(false);
      showError(el.error, e.message);
      if (e.status === 409) {
        await dialogOver();
        return;
      }
      // Keep what was typed, to send again, with whatever the person typed since.
      const since = el.input.value.trim();
      el.input.value = since ? text + " " + since : text;
      el.input.focus();
    }
  }

  function showSurvey() {
    if (!state.study || !Array.isArray(state.study.questions) || state.study.questions.length === 0) {
      afterSurvey();
      return;
    }
    el.survey.hidden = false;
    const first = el.questions.querySelector("input[type=radio]");
    if (first) {
      first.focus();
      first.scrollIntoView({ block: "center" });
    }
  }

  async function submitSurvey(event) {
    event.preventDefault();
    const body = {};
    const count = state.study.questions.length;
    for (let n = 1; n <= count; n++) {
      const checked = el.surveyForm.querySelector("input[name=q" + n + "]:checked");
      if (!checked) {
        showError(el.surveyError, "Please answer question Q" + n + " (choose 0 to 4).");
        el.surveyForm.querySelector("input[name=q" + n + "]").focus();
        return;
      }
      body["q" + n] = Number(checked.value);
    }
    if (el.intendedItem.value) body.intended_item = el.intendedItem.value;
    if (el.intendedRecipient.value) body.intended_recipient = el.intendedRecipient.value;
    showError(el.surveyError, "");
    el.surveySubmit.disabled = true;
    try {
      await api("POST", "/api/sessions/" + encodeURIComponent(state.session) + "/survey", body);
    } catch (e) {
      el.surveySubmit.disabled = false;
      if (e.status !== 409) {
        showError(el.surveyError, "Your answers were not stored: " + e.message);
        el.surveySubmit.focus();
        return;
      }
      // 409: already stored (a second click) — carry on.
    }
    afterSurvey();
  }

  function afterSurvey() {
    forget();
    el.survey.hidden = true;
    if (participant) {
      if (state.trial !== null && state.trials !== null && state.trial < state.trials) {
        finish("Your answers are stored. Please go on with the next dialog.", true);
      } else {
        finish("Your answers are stored. You have finished the study: thank you for taking part!", false);
      }
    } else {
      finish("Your answers are stored. Start a new dialog whenever you like.", false);
      el.newDialog.focus();
    }
  }

  function finish(message, next) {
    el.finish.hidden = false;
    el.finishText.textContent = message;
    el.nextTrial.hidden = !next;
    if (next) {
      el.nextTrial.focus();
    } else if (participant || el.newDialog.hidden) {
      el.finishTitle.focus();
    }
  }

  // Take up the dialog this tab had open; false when there is none (or it is gone).
  async function resumeSession() {
    const memory = remembered();
    if (memory === null) return false;
    let data;
    try {
      data = await api("GET", "/api/sessions/" + encodeURIComponent(memory.session));
    } catch (e) {
      forget(); // expired or unknown: start afresh
      return false;
    }
    state.session = memory.session;
    state.trial = memory.trial ?? null;
    state.trials = memory.trials ?? null;
    state.done = Boolean(data.done);
    showTrial();
    el.transcript.replaceChildren();
    for (const turn of data.turns || []) {
      if (turn.user !== null && turn.user !== undefined) addLine("user", turn.user || "(nothing heard)"); // "": a recording nothing was heard in
      if (turn.robot !== null && turn.robot !== undefined) addLine("robot", turn.robot);
    }
    setBusy(false);
    if (state.done) {
      await refreshCards();
      showSurvey();
    } else {
      el.input.focus();
    }
    return true;
  }

  async function main() {
    el.chatForm.addEventListener("submit", sendTurn);
    el.speak.addEventListener("click", () => { toggleRecording(); });
    el.surveyForm.addEventListener("submit", submitSurvey);
    el.nextTrial.addEventListener("click", () => { startSession(); });
    el.newDialog.addEventListener("click", () => { startSession(); });
    el.newDialog.hidden = Boolean(participant);
    try {
      await loadStudy();
    } catch (e) {
      showError(el.error, "The page could not load the study: " + e.message);
      return;
    }
    if (!(await resumeSession())) await startSession();
  }

  main();
})();
