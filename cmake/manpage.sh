#!/usr/bin/env bash
# Writes travsim(1) from the built executable's own --help texts (top level, every subcommand and
# their subcommands), so the man page cannot drift from the program.
# Usage: manpage.sh TRAVSIM_EXE VERSION OUT
set -euo pipefail
exe=$1 version=$2 out=$3

# Subcommand names: the lines under "Subcommands:" of a --help text.
subcommands() { "$exe" "$@" --help | awk '/^Subcommands:/{s=1; next} s && /^  [a-z]/{print $1}'; }

# troff-safe: backslashes doubled, a leading dot or quote escaped.
escape() { sed -e 's/\\/\\\\/g' -e "s/^\([.']\)/\\\\\&\1/"; }

section() {
  printf '.SS "%s"\n.nf\n' "travsim $*"
  "$exe" "$@" --help | sed "s|$exe|travsim|" | escape
  printf '.fi\n'
}

{
  printf '.TH TRAVSIM 1 "" "travsim %s" "User Commands"\n' "$version"
  printf '.SH NAME\ntravsim \\- robot traversal simulator and labelling tool (MuJoCo)\n'
  printf '.SH SYNOPSIS\n.B travsim\n[\\fIOPTIONS\\fR] \\fISUBCOMMAND\\fR ...\n'
  printf '.SH DESCRIPTION\n.nf\n'
  "$exe" --help | sed "s|$exe|travsim|" | escape
  printf '.fi\n.SH SUBCOMMANDS\n'
  for cmd in $(subcommands); do
    section "$cmd"
    for sub in $(subcommands "$cmd"); do section "$cmd" "$sub"; done
  done
  printf '.SH ENVIRONMENT\n.TP\n.B TRAVSIM_MODELS_DIR\n'
  printf 'Folder of the built-in robots; default: PREFIX/share/travsim/models beside the installed executable.\n'
  printf '.SH FILES\n.TP\n.I PREFIX/share/travsim/models\nthe built-in robots (MJCF and robot.json)\n'
  printf '.TP\n.I PREFIX/share/doc/travsim/openapi.yaml\nthe HTTP API of travsim serve\n'
} > "$out.tmp"
mv "$out.tmp" "$out"
