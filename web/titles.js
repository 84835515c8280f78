// The controls' tooltips: one for every control that has none in the markup.

/** Sets the tooltips; the map limits in them are the facade's `rules`. */
export function addTitles(rules) {
  const titles = {
    'tool-wall': 'Paint walls: click or drag on the grid', 'tool-erase': 'Erase walls, agents and targets',
    'tool-coop': 'Place a searcher (a cooperative agent)', 'tool-adv': 'Place an adversary, which tries to slow the team down',
    'tool-target': 'Place a target; the team does not know where it is', 'tool-move': 'Drag an agent or a target to another cell',
    rows: `Rows of the grid (3 to ${rules.maxSide})`, cols: `Columns of the grid (3 to ${rules.maxSide})`,
    resize: 'Resize to the rows and columns above; the border moves with the edge', clear: 'An empty map of this size',
    'map-select': 'Maps shipped in maps/', 'load-map': 'Load the chosen map', share: 'Copy a link that restores the map, roles, policies and seed',
    'import-file': 'Import a map (.txt) or a scenario (.json or .toml)', 'import-text': 'Paste a map or a scenario here',
    'import-apply': 'Import the pasted text', 'export-map': 'Download the map as text',
    'export-scenario': 'Download the map with its roles and settings as a scenario file',
    'coop-policy': "The team's policy: a classical planner or a trained policy (with its observation and measured result)",
    'adv-policy': "The adversaries' policy", compare: 'Play a second team policy on the same map, adversary and seed, side by side',
    'compare-policy': 'The second team policy', play: 'Play or pause (space)', step: 'One step (s)',
    speed: 'Steps per second', seed: 'The seed: the same seed replays the same episode',
    'reset-same': 'Restart with the same seed (r)', 'reset-new': 'Restart with a new seed (n)',
    trails: 'Show the last cells of each agent', heatmap: "Colour cells by the team's visits",
    'train-steps': 'Environment steps to train, summed over the 4 parallel environments',
    'train-start': 'Train on this map and seed in the background', 'train-pause': 'Pause (the policy so far is offered) or resume',
    'train-stop': 'Stop and keep the policy so far', 'download-weights': "Download the trained policy's weights",
    'download-manifest': "Download the trained policy's manifest", 'eval-run': 'Evaluate the chosen policies over many seeds',
    'eval-n': 'Instantiations to evaluate',
    'comm-radius': 'Empty: everyone hears everyone (the paper). A number: agents exchange what they know only within that many rows and columns',
    'knowledge-view': "Whose knowledge the board shows: the truth, or one searcher's copy",
  };
  for (const [id, title] of Object.entries(titles)) {
    const el = document.getElementById(id);
    if (el && !el.title) el.title = title;
  }
}
