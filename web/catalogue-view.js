// The catalogue's view: draws the three policy selects, the offers for teams that cannot play the drawn map, and the chosen policies' info, from the store.

import { SIDES, judgementKey, policyInfo, policyOptions, unfitTeams } from './catalogue.js';
import { state } from './state.js';
import { $, changed, forget, put, setText } from './dom.js';

/** The selects and the choice each shows. */
const SELECTS = { cooperative: 'coop-policy', adversary: 'adv-policy', compare: 'compare-policy' };

/** The options of one select, grouped under `optgroup`s by kind. */
function fillSelect(select, options) {
  const children = [];
  let group = null;
  let groupName = null;
  for (const { value, label, group: kind, disabled, title } of options) {
    const option = new Option(label, value);
    option.disabled = disabled;
    if (title) option.title = title;
    if (!kind) {
      groupName = null;
      children.push(option);
      continue;
    }
    if (kind !== groupName) {
      groupName = kind;
      group = document.createElement('optgroup');
      group.label = kind;
      children.push(group);
    }
    group.append(option);
  }
  select.replaceChildren(...children);
  forget(select);
}

/** One line per trained team that cannot play the drawn map: the reason, and buttons for its own map or roles. */
function fillOffers() {
  $('unfit-offers').replaceChildren(...unfitTeams().map(({ value, name, why, roles }) => {
    const li = document.createElement('li');
    const button = document.createElement('button');
    button.textContent = `load ${name}'s training map`;
    button.dataset.policy = value;
    button.title = why;
    li.append(`${name} cannot play this map. `, button);
    if (roles) {
      const adopt = document.createElement('button');
      adopt.textContent = 'use its roles here';
      adopt.dataset.roles = value;
      li.append(' ', adopt);
    }
    return li;
  }));
}

/** Draws the selects' options and offers when the catalogue or the map changed, and always the choice. */
export function renderPolicies() {
  // The store judges for one map and catalogue revision: the same key, the same options.
  if (changed('policies', judgementKey())) {
    for (const [key, id] of Object.entries(SELECTS)) fillSelect($(id), policyOptions(SIDES[key]));
    fillOffers();
  }
  for (const [key, id] of Object.entries(SELECTS)) put($(id), 'value', state.choice[key]);
  setText('policy-info', policyInfo());
}
