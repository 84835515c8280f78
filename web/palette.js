// The board's colours, read from style.css's custom properties: the stylesheet is their one place.
//
// The legend and the target table are styled with the same properties, so what the board draws
// and what the legend says cannot drift apart; a canvas needs them as strings, hence this read.

const NAMES = ['text', 'muted', 'line', 'wall', 'floor', 'grid', 'outside', 'coop', 'adv', 'target', 'found', 'spoofed', 'bad', 'bad-fill', 'label', 'heat', 'trail', 'trail-adv', 'link', 'told', 'false', 'inspect'];

/** The colours as `{ text, muted, line, wall, floor, ..., badFill, trailAdv }`, read once at start-up. */
export function readPalette(root = document.documentElement) {
  const style = getComputedStyle(root);
  const camel = (name) => name.replace(/-(\w)/g, (_, ch) => ch.toUpperCase());
  return Object.fromEntries(NAMES.map((name) => [camel(name), style.getPropertyValue(`--${name}`).trim()]));
}

/** The heatmap's colour at opacity `a` (`--heat` holds the red, green and blue). */
export const heatColor = (palette, a) => `rgba(${palette.heat}, ${a.toFixed(3)})`;
