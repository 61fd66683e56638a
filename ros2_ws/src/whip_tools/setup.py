from setuptools import find_packages, setup

package_name = 'whip_tools'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'The whip command: episodes, searches, the node launcher (whip up), replay, '
        'reports, benchmarks.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'whip = whip_tools.cli:main',
        ],
    },
)
