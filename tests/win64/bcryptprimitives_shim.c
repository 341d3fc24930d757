/*
 * A stand-in for Windows' bcryptprimitives.dll, for running the FMU's Windows binary under
 * Wine 8 (Debian 12), which does not have that DLL; Windows 10 and 11 do. The Rust standard
 * library (1.78 and newer) imports one function from it, ProcessPrng, to seed its hash maps;
 * this shim forwards it to RtlGenRandom (advapi32's SystemFunction036). It is only ever
 * placed beside tests/win64/fmu_smoke.exe by tests/python/test_fmu_win64.py, never into the
 * FMU.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000u ? 0x10000000u : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
