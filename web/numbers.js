// Reads what a person typed into a number field: a whole number within the field's range, or the reason it is refused in words that name the field.

/** `text` as a whole number from `lo` to `hi` for the field `field`: `{ n }`, or `{ error }` naming the field and the range. */
export function readWhole(field, text, lo, hi, unit = '') {
  const t = String(text ?? '').trim();
  const n = Number(t);
  if (t !== '' && Number.isInteger(n) && n >= lo && n <= hi) return { n };
  const what = t === '' ? 'empty' : `"${t}"`;
  return { error: `${field}: ${what} is not a whole number${unit ? ` of ${unit}` : ''} from ${lo} to ${hi}` };
}
