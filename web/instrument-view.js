// Draws the instruments of a played episode from state: the timeline slider and its step, the export buttons, the policy inspector's text, and the agent a person plays with how their episode ended.

import { optionLabel, learnedEntry } from './catalogue.js';
import { $, changed, forget, put, setDisabled, setText, setValue } from './dom.js';
import { roleList } from './editor.js';
import { ACTIONS, headNames } from './inspector.js';
import { state } from './state.js';
import { recordedSteps } from './timeline.js';

/** Draws the timeline, the exports, the inspector and the hand-played agent. */
export function renderInstruments() {
  const a = state.session.boards[0];
  renderTimeline(a);
  renderAgentChoices(a);
  renderInspector(a);
  const busy = state.recording !== null;
  for (const id of ['export-trajectory', 'export-gif', 'export-webm']) setDisabled(id, !a || busy);
  setText('export-gif', state.recording === 'gif' ? 'Encoding GIF ...' : 'Export GIF');
  setText('export-webm', state.recording === 'webm' ? 'Recording WebM ...' : 'Export WebM');
  setText('human-result', state.human.result);
  put($('you-adversary'), 'className', state.choice.versus ? 'active' : '');
  put(document.body.dataset, 'waiting', a?.frame.waiting ? 'true' : 'false');
}

/** The slider spans the recorded episode and stands at board A's step. */
function renderTimeline(a) {
  const recorded = recordedSteps();
  const slider = $('timeline');
  put(slider, 'max', String(recorded));
  setValue('timeline', a ? a.frame.step : 0);
  setDisabled('timeline', !a);
  setDisabled('step-back', !a || a.frame.step === 0);
  setText('timeline-label', a ? `step ${a.frame.step} of ${recorded}${a.frame.imported ? ' (imported)' : ''}` : 'nothing recorded yet');
}

/** The agents on the map by start digit and role, for the inspector and the Play by hand selects. */
function agentOptions(a) {
  const roles = a ? a.frame.roles : roleList(state.editor, state.rules);
  return roles.map((role, i) => [String(i), `${state.rules.agents[i]} (${role === 'adversary' ? 'adversary' : 'searcher'})`]);
}

/** Both selects list the map's agents; each is rebuilt only when that list changes. */
function renderAgentChoices(a) {
  const agentList = agentOptions(a);
  const key = agentList.map((o) => o.join()).join('|');
  for (const [id, none] of [['inspect-agent', 'nobody'], ['human-agent', 'nobody (every agent plays its policy)']]) {
    const select = $(id);
    if (changed(id, key)) {
      select.replaceChildren(new Option(none, ''), ...agentList.map(([value, label]) => new Option(label, value)));
      forget(select);
    }
  }
  put($('inspect-agent'), 'value', state.choice.inspect === null ? '' : String(state.choice.inspect));
  put($('human-agent'), 'value', state.choice.human === null ? '' : String(state.choice.human));
  setDisabled('human-agent', Boolean(a?.frame.imported));
  setDisabled('you-adversary', Boolean(a?.frame.imported));
}

const pct = (p) => p.toFixed(2);

/** What the inspected agent's policy sees and would do, in words (its arrows and window are on the board). */
function inspectorText(a, inspection) {
  if (state.choice.inspect === null) return 'choose an agent to see its action probabilities, head selector and observation window';
  if (!a) return 'press Play or Step: the inspector reads the playing policy';
  if (!inspection) return 'this agent is not on the map';
  const { probs, headProbs, window: area, lastAction, nextAction, policy, observation } = inspection;
  const lines = [`agent ${state.rules.agents[inspection.agent]}: ${policy}, ${observation} observation, step ${a.frame.step}`];
  if (probs) {
    const sum = probs.reduce((s, p) => s + p, 0);
    lines.push(`action probabilities: ${probs.map((p, k) => `${ACTIONS[k]} ${pct(p)}`).join(', ')} (sum ${pct(sum)})`);
  } else if (inspection.goal) {
    const { candidates, chosen } = inspection.goal;
    const words = { planner: "lure's step", press: 'press past the agent in the way', wait: 'wait' };
    const name = (c) => (c.kind === 'frontier' ? `frontier at row ${c.cell[0]}, column ${c.cell[1]}` : words[c.kind] ?? c.kind);
    lines.push(`goal: ${name(candidates[chosen])} (${pct(candidates[chosen].prob)})`);
    lines.push(`candidates: ${candidates.map((c) => `${name(c)} ${pct(c.prob)}`).join('; ')}`);
  } else if (a.frame.imported) {
    lines.push('an imported episode plays its recorded actions: no policy acts, the arrow is the recorded move');
  } else {
    lines.push('a planner: it draws from no probabilities; the arrow is its move');
  }
  if (headProbs.length) {
    const names = headNames(learnedEntry(a.policy) ?? { manifest: '{}' });
    lines.push(`head selector: ${headProbs.map((p, k) => `${names[k] ?? `head ${k + 1}`} ${pct(p)}`).join(', ')}`);
  }
  lines.push(area ? `observation window: rows ${area[0]}-${area[2]}, columns ${area[1]}-${area[3]}` : 'observation window: none (the paper\'s observation reads the walls around and the whole board)');
  const name = (k) => (k === null || k === undefined ? '-' : ACTIONS[k]);
  lines.push(`last move ${name(lastAction)}${nextAction !== null && nextAction !== undefined ? `, recorded next move ${name(nextAction)}` : ''}`);
  return lines.join('\n');
}

function renderInspector(a) {
  const inspection = a?.inspection ?? null;
  if (!changed('inspector', a?.frame, inspection, state.choice.inspect)) return;
  setText('inspector', inspectorText(a, inspection));
  put($('inspector').dataset, 'probs', inspection?.probs ? inspection.probs.map(pct).join(',') : '');
  put($('inspector').dataset, 'kind', !inspection ? '' : inspection.probs ? 'learned' : inspection.goal ? 'goal' : 'planner');
  put($('inspector').dataset, 'window', inspection?.window ? inspection.window.join(',') : '');
  // The team's name as the select shows it, for the caption of what is inspected.
  put($('inspector'), 'title', a ? `inspecting on board A: ${optionLabel(a.policy === 'imported' ? state.choice.cooperative : a.policy, 'cooperative')}` : '');
}
