// Numbers as smoothctl prints them.

// ---- Numbers as smoothctl prints them: %.2f and %.4g. ----
function num(v) {
  return typeof v === 'number' ? v :
      v === 'NaN'              ? NaN :
      v === 'Infinity'         ? Infinity :
      v === '-Infinity'        ? -Infinity :
                                 Number(v);
}
// C's printf rounds the double's exact decimal value, ties to even; JavaScript's toFixed
// and toPrecision round ties up. Both from the exact digits (toFixed(100) is exact for
// |v| < 1e21 down to ~1e-40, beyond any value a tie could matter for here).
function exactDigits(a) {
  const [whole, fraction] = a.toFixed(100).split('.');
  return {digits: whole + fraction, point: whole.length};
}
// The digit string rounded to its first `keep` digits, ties to even: [digits, carried].
function roundDigits(digits, keep) {
  if (keep < 0) return ['', false];
  const rest = digits.slice(keep);
  let head = digits.slice(0, keep).split('').map(Number);
  const up = rest[0] > '5' ||
      (rest[0] === '5' &&
       (/[1-9]/.test(rest.slice(1)) || (head.length > 0 && head[head.length - 1] % 2 === 1)));
  let carried = false;
  if (up) {
    let i = head.length - 1;
    while (i >= 0 && head[i] === 9) head[i--] = 0;
    if (i >= 0)
      head[i] += 1;
    else {
      head.unshift(1);
      carried = true;
    }
  }
  return [head.join(''), carried];
}
function fixed2(v) {  // printf("%.2f")
  if (!Number.isFinite(v)) return Number.isNaN(v) ? 'nan' : v > 0 ? 'inf' : '-inf';
  const a = Math.abs(v);
  if (a >= 1e21) return v.toFixed(2);
  const {digits, point} = exactDigits(a);
  let [head] = roundDigits(digits, point + 2);
  head = head.padStart(3, '0');
  const body = head.slice(0, head.length - 2).replace(/^0+(?=\d)/, '') + '.' + head.slice(-2);
  return (v < 0 || Object.is(v, -0) ? '-' : '') + body;
}
function general4(v) {  // printf("%.4g")
  if (!Number.isFinite(v)) return Number.isNaN(v) ? 'nan' : v > 0 ? 'inf' : '-inf';
  if (v === 0) return Object.is(v, -0) ? '-0' : '0';
  const a = Math.abs(v);
  const sign = v < 0 ? '-' : '';
  if (a >= 1e21 || a < 1e-40) return sign + a.toPrecision(4);
  const {digits, point} = exactDigits(a);
  const first = digits.search(/[1-9]/);
  const [head, carried] = roundDigits(digits, first + 4);
  const exponent = point + (carried ? 1 : 0) - head.search(/[1-9]/) - 1;
  const significant = head.slice(head.search(/[1-9]/)).slice(0, 4).padEnd(4, '0');
  const strip = (s) => (s.includes('.') ? s.replace(/0+$/, '').replace(/\.$/, '') : s);
  if (exponent < -4 || exponent >= 4) {
    const mantissa = strip(significant[0] + '.' + significant.slice(1));
    const e = Math.abs(exponent);
    return sign + mantissa + 'e' + (exponent < 0 ? '-' : '+') + (e < 10 ? '0' + e : String(e));
  }
  let body;
  if (exponent >= 0) {
    body = significant.slice(0, exponent + 1) + '.' + significant.slice(exponent + 1);
  } else {
    body = '0.' +
        '0'.repeat(-exponent - 1) + significant;
  }
  return sign + strip(body);
}
