// A file that is not: the check must name it.
#include <cstdio>

int Add( int a,int b ){return a+b;}
