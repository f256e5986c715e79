// The project's IDL read by a standard parser other than Cyclone's idlc: Foxglove's OMG IDL
// parser (@foxglove/omgidl-parser, as Foxglove Studio and MCAP tooling use it). Checks that
//   - the file parses, and every struct the file declares comes out (same names, same order);
//   - every struct is @final (XCDR1 on the wire, which PlotJuggler's decoder needs);
//   - no struct, field or module name is an OMG IDL 4.2 keyword (a lenient parser accepts some,
//     e.g. `out`; fastddsgen and other strict ones do not), compared case-insensitively as the
//     standard requires.
// Usage: node idl_check.mjs FILE.idl. Exit 0 ok, 1 a finding (each printed), 2 bad usage.
import { readFileSync } from "node:fs";
import { parseIDL } from "@foxglove/omgidl-parser";

// OMG IDL 4.2, section 7.2.4 (keywords), building blocks included.
const KEYWORDS = new Set(`abstract any alias attribute bitfield bitmask bitset boolean case char component
connector const consumes context custom default double exception emits enum eventtype factory FALSE
finder fixed float getraises getter home import in inout interface local long manages map mirrorport
module multiple native Object octet oneway out primarykey private port porttype provides public
publishes raises readonly setraises setter sequence short string struct supports switch TRUE
truncatable typedef typeid typename typeprefix unsigned union uses ValueBase valuetype void wchar
wstring int8 uint8 int16 int32 int64 uint16 uint32 uint64`
  .split(/\s+/).filter(Boolean).map((k) => k.toLowerCase()));

const file = process.argv[2];
if (!file) {
  console.error("usage: node idl_check.mjs FILE.idl");
  process.exit(2);
}
const text = readFileSync(file, "utf8");
const findings = [];
let defs;
try {
  defs = parseIDL(text);
} catch (e) {
  console.error(`${file}: @foxglove/omgidl-parser rejects it: ${e.message}`);
  process.exit(1);
}

// What the file declares, from its text (comments removed), to hold the parser's output against.
const code = text.replace(/\/\/.*$/gm, "").replace(/\/\*[\s\S]*?\*\//g, "");
const declared = [...code.matchAll(/\bstruct\s+([A-Za-z_]\w*)/g)].map((m) => m[1]);
const modules = [...code.matchAll(/\bmodule\s+([A-Za-z_]\w*)/g)].map((m) => m[1]);
const parsed = defs.filter((d) => d.aggregatedKind === "struct").map((d) => d.name.split("::").pop());
if (JSON.stringify(parsed) !== JSON.stringify(declared)) {
  findings.push(`structs: the file declares [${declared}] but the parser gives [${parsed}]`);
}
for (const m of modules) {
  if (KEYWORDS.has(m.toLowerCase())) findings.push(`module ${m}: an OMG IDL keyword`);
}
for (const d of defs) {
  const short = d.name.split("::").pop();
  if (KEYWORDS.has(short.toLowerCase())) findings.push(`struct ${d.name}: an OMG IDL keyword`);
  if (d.aggregatedKind === "struct" && !(d.annotations && d.annotations.final)) {
    findings.push(`struct ${d.name}: not @final (the wire must stay XCDR1)`);
  }
  for (const f of d.definitions ?? []) {
    if (KEYWORDS.has(f.name.toLowerCase())) {
      findings.push(`${d.name}.${f.name}: an OMG IDL keyword (strict parsers such as fastddsgen reject it)`);
    }
  }
}
if (findings.length > 0) {
  for (const f of findings) console.error(`${file}: ${f}`);
  process.exit(1);
}
console.log(`${file}: ${parsed.length} structs parsed by @foxglove/omgidl-parser, all @final, no keyword`);
