<?xml version="1.0" encoding="utf-8"?>
<!-- Merge these two ItemGroups into the PLC project file (.plcproj) and put the files in the
     folder {{ folder }} beside it. {{ comment }} -->
<Project xmlns="http://schemas.microsoft.com/developer/msbuild/2003">
  <ItemGroup>
    <Folder Include="{{ folder }}" />
  </ItemGroup>
  <ItemGroup>
{%- for f in files %}
    <Compile Include="{{ folder }}\{{ f }}">
      <SubType>Code</SubType>
    </Compile>
{%- endfor %}
  </ItemGroup>
</Project>
