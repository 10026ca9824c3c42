// Shadow-map pass: depth only (the target has no colour attachment).

void main() {
}
