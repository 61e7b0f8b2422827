# flash-use.awk — bytes of .text/.rodata the linker kept from each input
# archive, from a GNU ld map file (after --gc-sections: only what is used).
# usage: awk -f flash-use.awk firmware.map
/^Linker script and memory map/ { in_map = 1 }
!in_map { next }
# a section line: " .text.name  0xADDR  0xSIZE  file" (or the name alone on
# one line and "0xADDR 0xSIZE file" on the next)
/^ \.(text|rodata)/ {
    if (NF >= 4) { add($3, $4) } else { pending = 1 }
    next
}
pending && /^ +0x/ { add($2, $3); pending = 0; next }
{ pending = 0 }
function add(size, file,    lib) {
    lib = file
    sub(/\(.*$/, "", lib)
    sub(/^.*\//, "", lib)
    bytes[lib] += hex(size)
}
function hex(s,    i, n, c) {  # "0x1a2b" -> 6699 (mawk has no strtonum)
    n = 0
    for (i = 3; i <= length(s); ++i) {
        c = index("0123456789abcdef", tolower(substr(s, i, 1))) - 1
        n = n * 16 + c
    }
    return n
}
END { for (l in bytes) printf "%s %d\n", l, bytes[l] }
