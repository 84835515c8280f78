// The episode as a film: board A's recorded episode drawn again frame by frame on a canvas of its own and encoded as an animated GIF (gifenc, from web/node_modules) or as WebM (MediaRecorder on that canvas), at the chosen speed.

import { Sim } from './pkg/adversar_wasm.js';
import { cellSize, drawBoard } from './board.js';
import { colCount, rowCount } from './editor.js';
import { readPalette } from './palette.js';
import { SPEEDS, state } from './state.js';
import { trajectoryText } from './timeline.js';

/** The film's size: its longer side in pixels. */
const FILM_PX = 400;
/** The most frames per second a film plays (the fastest speeds play at this rate). */
const MAX_FPS = 50;

/** Steps per second of the film: the chosen speed, at most `MAX_FPS`. */
const filmFps = () => Math.min(MAX_FPS, SPEEDS[state.choice.speed]);

/** Every frame of board `board`'s recorded episode, from its start to its end, played again from its trajectory. */
function framesOf(board) {
  const sim = Sim.fromTrajectory(trajectoryText(board));
  try {
    const frames = [sim.frame()];
    while (sim.step()) frames.push(sim.frame());
    return frames;
  } finally {
    sim.free();
  }
}

/** A canvas and a function drawing frame `f` on it as the board shows it (trails and heatmap as chosen). */
function filmCanvas() {
  const { editor, rules, choice } = state;
  const cell = cellSize(FILM_PX, rowCount(editor), colCount(editor));
  const canvas = document.createElement('canvas');
  const palette = readPalette();
  const draw = (frame) => drawBoard(canvas, {
    editor, rules, problems: [], frame, cell, trails: choice.trails, heatmap: choice.heatmap, knowledge: null,
  }, palette);
  return { canvas, draw };
}

const breathe = () => new Promise((resolve) => { setTimeout(resolve, 0); });

/** Board `board`'s episode as an animated GIF (bytes), a frame per step at the chosen speed; `progress(done, total)` is told as it goes. */
export async function gifBytes(board, progress = () => {}) {
  const gifenc = await import('./node_modules/gifenc/dist/gifenc.esm.js').catch(() => null);
  if (!gifenc) throw new Error('the GIF encoder gifenc is not installed (npm ci in web/)');
  const frames = framesOf(board);
  const { canvas, draw } = filmCanvas();
  const gif = gifenc.GIFEncoder();
  // GIF delays are in hundredths of a second; browsers play anything under 20 ms slower.
  const delay = Math.max(20, Math.round(1000 / filmFps()));
  for (const [k, frame] of frames.entries()) {
    draw(frame);
    const { data } = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
    const palette = gifenc.quantize(data, 128);
    gif.writeFrame(gifenc.applyPalette(data, palette), canvas.width, canvas.height, { palette, delay: k === frames.length - 1 ? 2000 : delay });
    if (k % 20 === 19) {
      progress(k + 1, frames.length);
      await breathe();
    }
  }
  gif.finish();
  return gif.bytes();
}

/** Board `board`'s episode as WebM video (bytes), recorded off its own canvas at the chosen speed. */
export async function webmBytes(board, progress = () => {}) {
  if (typeof MediaRecorder === 'undefined') throw new Error('this browser has no MediaRecorder to record video with');
  const frames = framesOf(board);
  const { canvas, draw } = filmCanvas();
  draw(frames[0]);
  const fps = filmFps();
  const stream = canvas.captureStream(fps);
  const type = ['video/webm;codecs=vp9', 'video/webm;codecs=vp8', 'video/webm'].find((t) => MediaRecorder.isTypeSupported(t));
  if (!type) throw new Error('this browser cannot record WebM');
  const recorder = new MediaRecorder(stream, { mimeType: type });
  const chunks = [];
  recorder.ondataavailable = (event) => { if (event.data.size) chunks.push(event.data); };
  const stopped = new Promise((resolve) => { recorder.onstop = resolve; });
  recorder.start();
  const started = performance.now();
  for (const [k, frame] of frames.entries()) {
    // Each frame shows at its own time, so the film keeps the speed however long drawing takes.
    const wait = started + (k * 1000) / fps - performance.now();
    if (wait > 0) await new Promise((resolve) => { setTimeout(resolve, wait); });
    draw(frame);
    if (k % 20 === 19) progress(k + 1, frames.length);
  }
  // The last frame stays a moment.
  await new Promise((resolve) => { setTimeout(resolve, 500); });
  recorder.stop();
  await stopped;
  for (const track of stream.getTracks()) track.stop();
  return new Uint8Array(await new Blob(chunks, { type }).arrayBuffer());
}
