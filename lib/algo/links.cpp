// The family link check's program (lib/CMakeLists.txt, texkit_family): it
// does nothing; linking it with the whole of one family's archive proves
// that the family needs no family it does not name.
int main()
{
    return 0;
}
